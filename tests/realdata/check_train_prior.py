#!/usr/bin/env python3
"""Real-data guard (issue 37): a model trained on one set plus one function with --prior
carries the prior's function and style metrics, and `sort` with it labels the other pieces
as the same run of `experiment chess --prior` does (the two paths agree run for run).

Usage: check_train_prior.py TURNSTYLE PRIOR_MODEL DATA_DIR WORK_DIR [STYLE FUNCTION]...
DATA_DIR/manifest.csv: complete sets (every style x function once); each STYLE FUNCTION pair
is one run (its set and its function known). Without pairs: the first set and first function.
"""
import csv
import json
import os
import subprocess
import sys


def run(cmd):
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:2])} failed ({done.returncode}): {done.stderr.strip()}")
    return done.stdout


def write_manifest(path, rows, data, labelled):
    with open(path, "w", newline="") as f:
        f.write("path,style,function\n")
        for r in rows:
            full = os.path.join(data, r["path"])
            f.write(f"{full},{r['style']},{r['function']}\n" if labelled else f"{full},,\n")


def main(argv):
    if len(argv) < 5 or len(argv) % 2 == 0:
        print(__doc__, file=sys.stderr)
        return 2
    cli, prior, data, work = argv[1:5]
    os.makedirs(work, exist_ok=True)
    with open(os.path.join(data, "manifest.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    pairs = list(zip(argv[5::2], argv[6::2])) or [(rows[0]["style"], rows[0]["function"])]
    experiment = json.loads(run([cli, "experiment", "chess", "--data", data, "--descriptors", "all", "--prior", prior, "--json", "--quiet"]))
    by_run = {(r["style"], r["function"]): r for r in experiment["single"]["runs"]}
    failed = False
    for style, function in pairs:
        known = [r for r in rows if r["style"] == style or r["function"] == function]
        unknown = [r for r in rows if r not in known]
        write_manifest(os.path.join(work, "known.csv"), known, data, True)
        write_manifest(os.path.join(work, "unknown.csv"), unknown, data, False)
        model = os.path.join(work, "model.tsm")
        trained = json.loads(run([cli, "train", os.path.join(work, "known.csv"), "-o", model, "--prior", prior, "--json", "--quiet"]))
        carried = trained.get("prior", {})
        if not (carried.get("carried_function") and carried.get("carried_style")):
            print(f"{style}/{function}: train --prior carried {carried} (expected both sides)", file=sys.stderr)
            failed = True
        sorted_doc = json.loads(run([cli, "sort", "--model", model, os.path.join(work, "unknown.csv"), "--json", "--quiet"]))
        labels = {a["path"]: a for a in sorted_doc["assignments"]}
        total = function_wrong = style_wrong = 0
        for r in unknown:
            got = labels[os.path.join(data, r["path"])]
            f, s = got["function"] != r["function"], got["style"] != r["style"]
            function_wrong += f
            style_wrong += s
            total += f or s
        expected = by_run[(style, function)]
        want = (expected["total"], expected["function_mismatches"], expected["style_mismatches"])
        print(f"{style}/{function}: train --prior + sort {total}/{function_wrong}/{style_wrong}, experiment --prior {want[0]}/{want[1]}/{want[2]}")
        failed |= (total, function_wrong, style_wrong) != want
    return 1 if failed else 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except RuntimeError as e:
        print(e, file=sys.stderr)
        sys.exit(1)
