#!/usr/bin/env bash
# Side-by-side eigensolver benchmark on the same matrices: ours vs SciPy eigsh (stock Debian
# python3-scipy). Prints wall and CPU seconds, peak RSS, agreement and the ratios.
# Usage: tools/bench/eigs.sh BUILD_DIR VERTICES K [MESH_FILE]
set -euo pipefail
build=$1; n=$2; k=$3; mesh=${4:-}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$build/tools/bench/bench_eigs" make "$dir" --vertices "$n" ${mesh:+--mesh "$mesh"}
run() {  # run NAME CMD...: prints "NAME wall cpu rss_mb"
  local name=$1; shift
  /usr/bin/time -f "$name %e %U %S %M" -o "$dir/$name.time" "$@" > "$dir/$name.out" 2>&1 || { cat "$dir/$name.out"; exit 1; }
  cat "$dir/$name.out"
}
run ours "$build/tools/bench/bench_eigs" solve "$dir" --k "$k"
run scipy /usr/bin/python3 "$(dirname "$0")/scipy_eigsh.py" "$dir" "$k" -1.0
/usr/bin/python3 - "$dir" <<'PY'
import sys, numpy as np
d = sys.argv[1]
def t(name):
    f = open(f"{d}/{name}.time").read().split()
    return float(f[1]), float(f[2]) + float(f[3]), float(f[4]) / 1024
a, b = np.loadtxt(f"{d}/ours.txt"), np.loadtxt(f"{d}/scipy.txt")
rel = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b)))
(ow, oc, om), (sw, sc, sm) = t("ours"), t("scipy")
print(f"wall  ours {ow:8.2f} s  scipy {sw:8.2f} s  ratio scipy/ours {sw/ow:5.2f}")
print(f"cpu   ours {oc:8.2f} s  scipy {sc:8.2f} s  ratio scipy/ours {sc/oc:5.2f}")
print(f"rss   ours {om:8.0f} MB scipy {sm:8.0f} MB ratio ours/scipy {om/sm:5.2f}")
print(f"eigenvalues agree to {rel:.1e} (relative, max over k)")
PY
