#!/usr/bin/env python3
"""Real-data guard of the live group decision (issue 19): each real chess set in turn comes onto
the (simulated) turntable as one group named by its set, out of order, against a model of the
other sets; `serve --sort` must place at least MIN_RIGHT of all the pieces' functions right,
and never fewer than the pieces' own labels do (the uniqueness constraint must help, not
hurt). Prints both counts.

Usage: check_groups.py TURNSTYLE DATA_DIR outline|3d MIN_RIGHT
DATA_DIR/manifest.csv: complete sets (fetch_chess.sh writes two: 4 sets × 5 functions, and
knights/ with 3 sets × 6 functions).
"""
import csv
import json
import os
import subprocess
import sys
import tempfile

SCAN_ORDER = ["queen", "pawn", "king", "knight", "rook", "bishop"]  # the order the scanner sends them


def main(argv):
    if len(argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    cli, data, descriptors, min_right = argv[1], os.path.abspath(argv[2]), argv[3], int(argv[4])
    with open(os.path.join(data, "manifest.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    sets = sorted({r["style"] for r in rows})
    functions = {r["function"] for r in rows}
    order = [f for f in SCAN_ORDER if f in functions] + sorted(functions - set(SCAN_ORDER))
    grouped = own = 0
    with tempfile.TemporaryDirectory() as tmp:
        for held in sets:
            library = os.path.join(tmp, held + ".csv")
            with open(library, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["path", "style", "function"])
                for r in rows:
                    if r["style"] != held:
                        w.writerow([os.path.join(data, r["path"]), r["style"], r["function"]])
            model = os.path.join(tmp, held + ".model")
            train = subprocess.run([cli, "train", library, "-o", model, "--descriptors", descriptors, "--quiet"], capture_output=True, text=True)
            if train.returncode != 0:
                print(f"train without {held} failed: {train.stderr.strip()}", file=sys.stderr)
                return 1
            pieces = {r["function"]: os.path.join(data, r["path"]) for r in rows if r["style"] == held}
            serve = subprocess.run([cli, "serve", "--model", model, "--journal", os.path.join(tmp, held + ".journal"), "--simulate"] +
                                   [pieces[f] for f in order] + ["--sort", "--group-name", held], capture_output=True, text=True)
            if serve.returncode != 0:
                print(f"serve of {held} failed ({serve.returncode}): {serve.stderr.strip()}", file=sys.stderr)
                return 1
            lines = [json.loads(l) for l in serve.stdout.splitlines()]
            scans = {l["scan_id"]: l for l in lines if l["type"] == "scan"}
            decisions = [l for l in lines if l["type"] == "group_sort"]
            if len(scans) != len(order) or len(decisions) != 1 or "assignments" not in decisions[0]:
                print(f"{held}: expected {len(order)} scan lines and one group_sort, got {serve.stdout}", file=sys.stderr)
                return 1
            set_own = sum(scans[i + 1]["function"] == f for i, f in enumerate(order))
            set_grouped = sum(a["function"] == order[a["scan_id"] - 1] and a["style"] == held for a in decisions[0]["assignments"])
            print(f"{held} on the turntable, model of the other sets ({descriptors}): group_sort {set_grouped}/{len(order)}, own labels {set_own}/{len(order)}")
            grouped, own = grouped + set_grouped, own + set_own
    print(f"in all: group_sort {grouped}/{len(rows)} functions right, each piece's own labels {own}/{len(rows)} (bound {min_right})")
    if grouped < min_right or grouped < own:
        print("below the level reached" if grouped < min_right else "the group sort lost to the pieces' own labels", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
