#!/usr/bin/env bash
# Assignment benchmark on one matrix: ours vs SciPy linear_sum_assignment (python3-scipy).
# Usage: tools/bench/assignment.sh BUILD_DIR N [SEED]
# --help: this header.
case "${1:-}" in -h|--help) sed -n '2,/^# --help: this header/{/^# --help: this header/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;; esac
set -euo pipefail
build=$1; n=$2; seed=${3:-1}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$build/tools/bench/bench_assignment" "$n" "$seed" --write "$dir/cost.bin" | tee "$dir/ours.txt"
/usr/bin/python3 - "$dir" "$n" <<'PY'
import sys, time, numpy as np
from scipy.optimize import linear_sum_assignment
d, n = sys.argv[1], int(sys.argv[2])
c = np.fromfile(f"{d}/cost.bin").reshape((n, n), order="F")
t = time.perf_counter(); r, k = linear_sum_assignment(c); s = time.perf_counter() - t
ours = open(f"{d}/ours.txt").read().split()
ot, oc = float(ours[3]), float(ours[6])
print(f"scipy {s:.4f} s  cost {c[r, k].sum():.6f}  time ratio ours/scipy {ot / s:.2f}  cost agrees to {abs(oc - c[r, k].sum()) / oc:.1e}")
PY
