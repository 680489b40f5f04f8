#!/usr/bin/env python3
"""Leave-sets-out guard (issue 37): runs `turnstyle experiment chess --folds K` and fails when
a fold learned its weights on one of the sets it is measured on, when a set is measured in no
fold or in two, or when the fraction of unknowns mismatched rises above its bound.

Usage: check_folds.py TURNSTYLE DATA_DIR DESCRIPTORS FOLDS BOUNDS [LABEL_BOUNDS]
BOUNDS: "total,function,style/total,function,style", fractions of the unknowns for single- and
multi-step assignment with the weights learned on the other folds (docs/results.md).
LABEL_BOUNDS: the same for the runs with the function and style metrics learned on the other
folds (label_metric.h).
"""
import sys

from experiment_guard import parse_bounds, run_chess


def main(argv):
    if len(argv) not in (6, 7):
        print(__doc__, file=sys.stderr)
        return 2
    cli, data, descriptors, folds, bounds_text = argv[1:6]
    bounds = parse_bounds(bounds_text)
    label_bounds = parse_bounds(argv[6]) if len(argv) == 7 else {}
    if bounds is None or label_bounds is None:
        return 2
    result = run_chess(cli, data, descriptors, ["--folds", folds])
    if result is None:
        return 1
    failed = False
    measured_in = {}
    for i, fold in enumerate(result["folds"]):
        leaked = set(fold["test_sets"]) & set(fold["learned_on"])
        if leaked:
            print(f"fold {i + 1} learned on the sets it is measured on: {sorted(leaked)}", file=sys.stderr)
            failed = True
        for s in fold["test_sets"]:
            measured_in.setdefault(s, []).append(i + 1)
    every = set(result["folds"][0]["test_sets"]) | set(result["folds"][0]["learned_on"])
    if len(result["folds"]) != int(folds) or set(measured_in) != every or any(len(v) != 1 for v in measured_in.values()):
        print(f"expected {folds} folds measuring each of {len(every)} sets once, got {measured_in}", file=sys.stderr)
        failed = True
    print(f"real chess, {descriptors}, {folds} folds of {len(every)} sets, weights learned on the other folds: "
          f"fraction of the unknowns mismatched (measured / bound)")
    rows = [(name, name, bounds[name]) for name in ("single", "multistep")]
    rows += [("label_" + name, name, label_bounds[name]) for name in label_bounds]
    for name, step, bound in rows:
        f = result["fractions"][name]
        measured = [f["total"], f["function_mismatches"], f["style_mismatches"]]
        base = result["fractions"]["baseline_" + step]
        over = [m > b + 1e-9 for m, b in zip(measured, bound)]
        cells = ", ".join(f"{label} {m:.3f} / {b:.3f}{' OVER' if o else ''}"
                          for label, m, b, o in zip(("total", "function", "style"), measured, bound, over))
        print(f"  {name}: {cells}  (each run's training labels only: {base['total']:.3f} / {base['function_mismatches']:.3f} / "
              f"{base['style_mismatches']:.3f})")
        failed |= any(over)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
