#!/usr/bin/env python3
"""Real-data guard (issue 18): runs `turnstyle experiment chess` on the pieces fetched by
fetch_chess.sh and fails when a mean mismatch count rises above its bound.

Usage: check_chess.py TURNSTYLE DATA_DIR outline|3d|all all|training|default BOUNDS [PRIOR_MODEL PRIOR_DATA_DIR]
(default: no --weights flag, which must mean training.) PRIOR_MODEL: a model trained (`train`)
on the sets of PRIOR_DATA_DIR, passed as --prior: the document must name those sets, none of
them in DATA_DIR, and the experiment on PRIOR_DATA_DIR itself must refuse that prior.
BOUNDS: six numbers "total,function,style/total,function,style" for single-step/multi-step,
the levels reached (docs/results.md) plus a margin of 0.4 mismatch per run (eight runs of the
twenty one mismatch worse) for floating-point ties that break differently on other builds.
DATA_DIR/manifest.csv: complete sets, every style x function once (fetch_chess.sh).
"""
import csv
import os
import subprocess
import sys

from experiment_guard import parse_bounds, run_chess


def prior_checked(cli, descriptors, flags, result, prior_data):
    """The prior's sets are named and disjoint from the data's; on its own sets it is refused."""
    learned_on = set(result.get("prior", {}).get("learned_on", []))
    with open(os.path.join(prior_data, "manifest.csv"), newline="") as f:
        corpus = {row["style"] for row in csv.DictReader(f)}
    data = {s["style"] for s in result["shapes"]}
    if learned_on != corpus or learned_on & data:
        print(f"prior learned on {sorted(learned_on)}: expected the corpus's {sorted(corpus)}, none of the data's {sorted(data)}",
              file=sys.stderr)
        return False
    run = subprocess.run([cli, "experiment", "chess", "--data", prior_data, "--descriptors", descriptors, *flags, "--quiet"],
                         capture_output=True, text=True, check=False)
    if run.returncode != 2 or "which the data holds" not in run.stderr:
        print(f"the prior on its own sets: exit {run.returncode}, {run.stderr.strip()!r} (expected a refusal)", file=sys.stderr)
        return False
    print(f"prior learned on {', '.join(sorted(learned_on))}; refused on those sets")
    return True


def main(argv):
    if len(argv) not in (6, 8):
        print(__doc__, file=sys.stderr)
        return 2
    cli, data, descriptors, weights, bounds_text = argv[1:6]
    prior, prior_data = argv[6:8] if len(argv) == 8 else (None, None)
    bounds = parse_bounds(bounds_text)
    if bounds is None:
        return 2
    flags = [] if weights == "default" else ["--weights", weights]
    if prior:
        flags += ["--prior", prior]
    result = run_chess(cli, data, descriptors, flags)
    if result is None:
        return 1
    if prior and not prior_checked(cli, descriptors, flags, result, prior_data):
        return 1
    expected = "training" if weights == "default" else weights
    if result["weights"] != expected or ("distances" in result) != (expected == "all"):
        print(f"weights '{result['weights']}' (expected {expected}); an all-label D_f "
              f"{'present' if 'distances' in result else 'absent'} (only the all-label setting holds one)", file=sys.stderr)
        return 1
    runs = len(result["single"]["runs"])
    shapes = len(result["shapes"])
    styles = len({s["style"] for s in result["shapes"]})
    functions = len({s["function"] for s in result["shapes"]})
    if runs != styles * functions or shapes != runs or styles < 3:
        print(f"expected one run per style x function of at least 3 complete sets, got {runs} runs of {shapes} shapes", file=sys.stderr)
        return 1
    unknowns = (styles - 1) * (functions - 1)
    failed = False
    print(f"real chess ({styles} sets x {functions} functions), {descriptors}, weights from {weights} labels"
          f"{', metrics carried from ' + prior if prior else ''}: "
          f"mean mismatches per run of {unknowns} unknowns (measured / bound)")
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
