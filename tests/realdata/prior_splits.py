#!/usr/bin/env python3
"""Leave sets out with a prior (issue 37): for every way of putting K of DATA_DIR's sets into the
prior, a model is trained on CORPUS_DIR's sets plus those K, and `experiment chess --prior` runs
the protocol on DATA_DIR's remaining sets. Each split's mean mismatches per run are printed
beside the same runs with no prior and with a prior of CORPUS_DIR alone, then the means over the
splits. No split measures a set its prior learned on (the experiment refuses that).

Usage: prior_splits.py TURNSTYLE CORPUS_DIR DATA_DIR K WORK_DIR [DESCRIPTORS]
Both folders hold a manifest.csv of complete sets (tests/realdata/fetch_chess.sh's, or
tests/fixtures/real/chess); DESCRIPTORS as for train (default all).
"""
import csv
import itertools
import json
import os
import subprocess
import sys

KEYS = ("total", "function_mismatches", "style_mismatches")


def rows_of(folder):
    with open(os.path.join(folder, "manifest.csv"), newline="") as f:
        return [(folder, r) for r in csv.DictReader(f)]


def write_manifest(path, rows):
    with open(path, "w", newline="") as f:
        f.write("path,style,function\n")
        for folder, r in rows:
            f.write(f"{os.path.join(os.path.abspath(folder), r['path'])},{r['style']},{r['function']}\n")


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def experiment(cli, data, descriptors, prior):
    doc = json.loads(run([cli, "experiment", "chess", "--data", data, "--descriptors", descriptors, "--quiet", "--json",
                          *(["--prior", prior] if prior else [])]))
    unknowns = (len({s["style"] for s in doc["shapes"]}) - 1) * (len({s["function"] for s in doc["shapes"]}) - 1)
    return [doc[step]["mean"][k] for step in ("single", "multistep") for k in KEYS], unknowns


def main(argv):
    if len(argv) not in (6, 7):
        print(__doc__, file=sys.stderr)
        return 2
    cli, corpus_dir, data_dir, k, work = argv[1], argv[2], argv[3], int(argv[4]), argv[5]
    descriptors = argv[6] if len(argv) == 7 else "all"
    corpus, data = rows_of(corpus_dir), rows_of(data_dir)
    sets = list(dict.fromkeys(r["style"] for _, r in data))
    os.makedirs(work, exist_ok=True)
    corpus_prior = os.path.join(work, "corpus.tsm")
    write_manifest(os.path.join(work, "corpus.csv"), corpus)
    run([cli, "train", os.path.join(work, "corpus.csv"), "-o", corpus_prior, "--descriptors", descriptors, "--quiet"])
    sums = {name: [0.0] * 6 for name in ("none", "corpus", "corpus+K")}
    splits, unknowns = 0, 0
    print(f"mean mismatches per run, single-step total/function/style (multi-step after '|'); prior: none, corpus, corpus + {k} of the data's sets")
    for chosen in itertools.combinations(sets, k):
        split = os.path.join(work, f"split{splits}")
        os.makedirs(split, exist_ok=True)
        write_manifest(os.path.join(split, "prior.csv"), corpus + [(f, r) for f, r in data if r["style"] in chosen])
        write_manifest(os.path.join(split, "manifest.csv"), [(f, r) for f, r in data if r["style"] not in chosen])
        prior = os.path.join(split, "prior.tsm")
        run([cli, "train", os.path.join(split, "prior.csv"), "-o", prior, "--descriptors", descriptors, "--quiet"])
        cells = []
        for name, model in (("none", None), ("corpus", corpus_prior), ("corpus+K", prior)):
            figures, unknowns = experiment(cli, split, descriptors, model)
            sums[name] = [a + b for a, b in zip(sums[name], figures)]
            cells.append("/".join(f"{x:.2f}" for x in figures[:3]) + " | " + "/".join(f"{x:.2f}" for x in figures[3:]))
        splits += 1
        print(f"  prior adds {', '.join(chosen)}: " + "   ".join(cells), flush=True)
    print(f"over {splits} splits ({unknowns} unknowns per run), share mismatched: single total/function/style | multi-step")
    for name, total in sums.items():
        share = [100 * x / splits / unknowns for x in total]
        print(f"  prior {name:9s} " + " / ".join(f"{x:4.1f} %" for x in share[:3]) + " | " + " / ".join(f"{x:4.1f} %" for x in share[3:]))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except subprocess.CalledProcessError as e:
        print(f"{' '.join(e.cmd[:3])} failed ({e.returncode}): {e.stderr.strip()}", file=sys.stderr)
        sys.exit(1)
