#!/usr/bin/env python3
"""Real-data guard of classification across poses (issue 18): trains a model on one pose per
body (fetch_poses.sh's rest.csv: sixteen CGAL bodies, one style), classifies the bodies' other
poses (poses.csv) and fails when fewer than MIN_RIGHT of them get their body as the function.
Prints every miss and the count.

Usage: check_poses.py TURNSTYLE DATA_DIR outline|3d|all[+spectral]|spectral MIN_RIGHT
"""
import csv
import json
import os
import subprocess
import sys
import tempfile


def run(command):
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        sys.exit("%s failed (%d): %s" % (" ".join(command[:2]), done.returncode, done.stderr.strip()))
    return json.loads(done.stdout)


def main(argv):
    if len(argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    cli, data, features, min_right = argv[1], os.path.abspath(argv[2]), argv[3], int(argv[4])
    descriptors, _, spectral = features.partition("+")
    options = ["--descriptors", descriptors] + (["--spectral"] if spectral == "spectral" else [])
    with open(os.path.join(data, "poses.csv"), newline="") as f:
        poses = list(csv.DictReader(f))
    with tempfile.TemporaryDirectory() as tmp:
        model = os.path.join(tmp, "rest.model")
        run([cli, "train", os.path.join(data, "rest.csv"), "-o", model, "--json", "--quiet"] + options)
        results = run([cli, "classify", "--model", model, "--json", "--quiet"] +
                      [os.path.join(data, p["path"]) for p in poses])["results"]
    if len(results) != len(poses):
        print("expected %d results, got %d" % (len(poses), len(results)), file=sys.stderr)
        return 1
    right = 0
    for pose, result in zip(poses, results):
        if not result["function"]:
            print("%s: an empty label" % pose["path"], file=sys.stderr)
            return 1
        if result["function"] == pose["function"]:
            right += 1
        else:
            print("  %s: classified as %s (by %s)" % (pose["path"], result["function"], result["function_by"]))
    print("real bodies in other poses, %s, trained on one pose per body: %d of %d right (bound %d)"
          % (features, right, len(poses), min_right))
    return 0 if right >= min_right else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
