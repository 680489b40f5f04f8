#!/usr/bin/env python3
"""Real-crowns guard (issue 37) on one patient's 28 crowns (sjtu-0: style = quadrant, function =
tooth type). For each side in turn, a model of that side's 14 crowns (`train --descriptors 3d`):
- the other side's crowns sorted by `sort`, each quadrant with its name given, and each quadrant
  alone with no name (one new style): tooth types right;
- the other side's canines and first molars missing in turn, the other six of its quadrant the
  patient: `replace --strategy average` ranks the mirror quadrant's crown first.

And `experiment teeth` on the 28: each quadrant a new patient against the other three (tooth
types right), and every crown missing in turn (the mirror quadrant's first, weighted strategy).

Usage: check_crowns.py TURNSTYLE CROWN_DIR WORK_DIR MIN_NAMED MIN_UNNAMED MIN_MIRROR MIN_NEW_PATIENT MIN_WEIGHTED
(minimum counts of 28, 28, 8, 28 and 28; docs/results.md).
"""
import csv
import json
import os
import subprocess
import sys

REPLACED = ("canine", "molar-1")  # the missing teeth asked for (two per quadrant: CI time)
MIRROR = {"upper-right": "upper-left", "upper-left": "upper-right", "lower-right": "lower-left", "lower-left": "lower-right"}


def run(cli, *args):
    p = subprocess.run([cli, *args, "--quiet", "--json"], capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise RuntimeError(f"turnstyle {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")
    return json.loads(p.stdout) if p.stdout.strip() else None


def write(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["path", "style", "function"])
        w.writerows(rows)
    return path


def main(argv):
    if len(argv) != 9:
        print(__doc__, file=sys.stderr)
        return 2
    cli, crowns, work = argv[1], os.path.abspath(argv[2]), argv[3]
    minimum = [int(x) for x in argv[4:9]]
    os.makedirs(work, exist_ok=True)
    with open(os.path.join(crowns, "manifest.csv"), newline="") as f:
        rows = [(os.path.join(crowns, r["path"]), r["style"], r["function"]) for r in csv.DictReader(f)]
    named = unnamed = mirror = 0
    for side in ("right", "left"):
        known = [r for r in rows if r[1].endswith(side)]
        model = os.path.join(work, f"{side}.model")
        run(cli, "train", write(os.path.join(work, f"{side}.csv"), known), "-o", model, "--descriptors", "3d")
        for quadrant in sorted({MIRROR[r[1]] for r in known}):
            crowns_q = [r for r in rows if r[1] == quadrant]
            truth = {r[0]: r[2] for r in crowns_q}
            for given, label in (("named", quadrant), ("unnamed", "")):
                manifest = write(os.path.join(work, f"{quadrant}_{given}.csv"), [(r[0], label, "") for r in crowns_q])
                sorted_ = run(cli, "sort", "--model", model, manifest)
                right = sum(a["function"] == truth[a["path"]] for a in sorted_["assignments"])
                if given == "named":
                    named += right
                else:
                    unnamed += right
            for missing in [r for r in crowns_q if r[2] in REPLACED]:
                patient = write(os.path.join(work, "patient.csv"), [(r[0], "", r[2]) for r in crowns_q if r != missing])
                ranked = run(cli, "replace", "--model", model, "--patient", patient, "--missing", missing[2], "--strategy", "average")
                mirror += ranked["candidates"][0]["style"] == MIRROR[quadrant]
    teeth = run(cli, "experiment", "teeth", "--data", crowns)
    new_patient = teeth["new_patient"]["tooth_type_right"]
    weighted = next(r["top_is_counterpart"] for r in teeth["replacement"] if r["strategy"] == "weighted")
    failed = False
    print("real crowns (sjtu-0): a model of one side, the other side's crowns; experiment teeth on all 28 (measured / minimum):")
    for name, value, bound in (("tooth types, quadrant named", named, minimum[0]), ("tooth types, one new style", unnamed, minimum[1]),
                               ("mirror crown first as replacement", mirror, minimum[2]),
                               ("experiment teeth: tooth types, each quadrant a new patient", new_patient, minimum[3]),
                               ("experiment teeth: mirror crown first, weighted", weighted, minimum[4])):
        of = 8 if name.startswith("mirror") else 28
        over = value < bound
        failed |= over
        print(f"  {name}: {value} / {of} (minimum {bound}){' UNDER' if over else ''}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
