#!/usr/bin/env python3
"""Real-data guard (issue 18): runs `turnstyle experiment chess` on the pieces fetched by
fetch_chess.sh and fails when a mean mismatch count rises above its bound.

Usage: check_chess.py TURNSTYLE DATA_DIR outline|3d all|training BOUNDS
BOUNDS: six numbers "total,function,style/total,function,style" for single-step/multi-step,
the levels reached (docs/results.md) plus a margin of 0.4 mismatch per run (six runs of the
fifteen one mismatch worse) for floating-point ties that break differently on other builds.
"""
import json
import subprocess
import sys


def main(argv):
    if len(argv) != 6:
        print(__doc__, file=sys.stderr)
        return 2
    cli, data, descriptors, weights, bounds_text = argv[1:]
    steps = bounds_text.split("/")
    if len(steps) != 2:
        print("BOUNDS needs single/multi", file=sys.stderr)
        return 2
    bounds = {name: [float(x) for x in text.split(",")] for name, text in zip(("single", "multistep"), steps)}
    run = subprocess.run([cli, "experiment", "chess", "--data", data, "--descriptors", descriptors, "--weights", weights,
                          "--json", "--quiet"],
                         capture_output=True, text=True, check=False)
    if run.returncode != 0:
        print(f"experiment failed ({run.returncode}): {run.stderr.strip()}", file=sys.stderr)
        return 1
    result = json.loads(run.stdout)
    runs = len(result["single"]["runs"])
    if runs != 15:
        print(f"expected 15 runs (3 sets x 5 functions), got {runs}", file=sys.stderr)
        return 1
    failed = False
    print(f"real chess, {descriptors}, weights from {weights} labels: mean mismatches per run of 8 unknowns (measured / bound)")
    for name in ("single", "multistep"):
        mean = result[name]["mean"]
        measured = [mean["total"], mean["function_mismatches"], mean["style_mismatches"]]
        over = [m > b + 1e-9 for m, b in zip(measured, bounds[name])]
        cells = ", ".join(f"{label} {m:.2f} / {b:.2f}{' OVER' if o else ''}"
                          for label, m, b, o in zip(("total", "function", "style"), measured, bounds[name], over))
        print(f"  {name}: {cells}")
        failed |= any(over)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
