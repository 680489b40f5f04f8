#!/usr/bin/env bash
# Side-by-side eigensolver benchmark on the same matrices: ours vs SciPy eigsh (stock Debian
# python3-scipy, and the same with OpenBLAS when OPENBLAS_DIR names Debian's unpacked
# libopenblas0-pthread library folder, see get_openblas.sh). Prints wall and CPU seconds,
# peak RSS, agreement and the ratios. SCIPY_SYMMETRIC=1 adds SciPy with SuperLU in symmetric
# mode (with OpenBLAS when given); SCIPY_STOCK=0 leaves out stock SciPy (for repetitions);
# VECTORS=float32 has ours store the eigenvectors in single precision (EigenOptions::float_vectors).
# Needs python3-scipy (tools/bootstrap.sh --bench).
# Usage: [OPENBLAS_DIR=DIR] [SCIPY_SYMMETRIC=1] [SCIPY_STOCK=0] [VECTORS=float32] tools/bench/eigs.sh BUILD_DIR VERTICES K [MESH_FILE]
# --help: this header.
case "${1:-}" in -h|--help) sed -n '2,/^# --help: this header/{/^# --help: this header/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;; esac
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
run ours "$build/tools/bench/bench_eigs" solve "$dir" --k "$k" --vectors "${VECTORS:-double}"
peers=()
if [ "${SCIPY_STOCK:-1}" != 0 ]; then
  run scipy /usr/bin/python3 "$(dirname "$0")/scipy_eigsh.py" "$dir" "$k" -1.0
  cp "$dir/scipy.txt" "$dir/scipy.values"
  peers+=(scipy)
fi
if [ -n "${OPENBLAS_DIR:-}" ]; then
  # BENCHMARKING.md: time current OpenBLAS with OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE unset
  # in this one command (the script prints the kernel threadpoolctl reports).
  run openblas env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE LD_LIBRARY_PATH="$OPENBLAS_DIR" \
    /usr/bin/python3 "$(dirname "$0")/scipy_eigsh.py" "$dir" "$k" -1.0
  cp "$dir/scipy.txt" "$dir/openblas.values"
  peers+=(openblas)
fi
if [ -n "${SCIPY_SYMMETRIC:-}" ]; then
  if [ -n "${OPENBLAS_DIR:-}" ]; then
    run symmetric env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE LD_LIBRARY_PATH="$OPENBLAS_DIR" \
      /usr/bin/python3 "$(dirname "$0")/scipy_eigsh.py" "$dir" "$k" -1.0 symmetric
  else
    run symmetric /usr/bin/python3 "$(dirname "$0")/scipy_eigsh.py" "$dir" "$k" -1.0 symmetric
  fi
  cp "$dir/scipy.txt" "$dir/symmetric.values"
  peers+=(symmetric)
fi
/usr/bin/python3 - "$dir" "${peers[@]}" <<'PY'
import sys, numpy as np
d, peers = sys.argv[1], sys.argv[2:]
def t(name):
    f = open(f"{d}/{name}.time").read().split()
    return float(f[1]), float(f[2]) + float(f[3]), float(f[4]) / 1024
a = np.loadtxt(f"{d}/ours.txt")
ow, oc, om = t("ours")
for peer in peers:
    b = np.loadtxt(f"{d}/{peer}.values")
    rel = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b)))
    sw, sc, sm = t(peer)
    name = {"scipy": "scipy (stock BLAS)", "openblas": "scipy + OpenBLAS",
            "symmetric": "scipy, symmetric SuperLU" + (" + OpenBLAS" if "openblas" in peers else "")}[peer]
    print(f"== against {name}")
    print(f"wall  ours {ow:8.2f} s  peer {sw:8.2f} s  ratio peer/ours {sw/ow:5.2f}")
    print(f"cpu   ours {oc:8.2f} s  peer {sc:8.2f} s  ratio peer/ours {sc/oc:5.2f}")
    print(f"rss   ours {om:8.0f} MB peer {sm:8.0f} MB ratio ours/peer {om/sm:5.2f}")
    print(f"eigenvalues agree to {rel:.1e} (relative, max over k)")
PY
