"""What the real-data guards share: their BOUNDS argument and one `turnstyle experiment chess` run."""
import json
import subprocess
import sys


def parse_bounds(text):
    """'total,function,style/total,function,style' -> {'single': [...], 'multistep': [...]}, or None."""
    steps = text.split("/")
    if len(steps) != 2 or any(len(step.split(",")) != 3 for step in steps):
        print("BOUNDS needs three numbers for single-step, '/', three for multi-step", file=sys.stderr)
        return None
    return {name: [float(x) for x in step.split(",")] for name, step in zip(("single", "multistep"), steps)}


def run_chess(cli, data, descriptors, flags):
    """The JSON document of `experiment chess` on DATA with DESCRIPTORS and FLAGS, or None (reported)."""
    run = subprocess.run([cli, "experiment", "chess", "--data", data, "--descriptors", descriptors, *flags, "--json", "--quiet"],
                         capture_output=True, text=True, check=False)
    if run.returncode != 0:
        print(f"experiment failed ({run.returncode}): {run.stderr.strip()}", file=sys.stderr)
        return None
    return json.loads(run.stdout)
