#!/usr/bin/env bash
# Installs every Debian package turnstyle needs to build, test and fuzz. Idempotent: packages
# already present are left alone, and apt is not touched when nothing is missing.
# --bench adds the benchmarks' peers (SciPy, threadpoolctl) and the profiler (perf); CI does not need them.
# --help: this header.
case "${1:-}" in -h|--help) sed -n '2,/^# --help: this header/{/^# --help: this header/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;; esac
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git python3
  libeigen3-dev libspectra-dev libdraco-dev libtinygltf-dev nlohmann-json3-dev
  libusb-1.0-0-dev doctest-dev
  libsqlite3-dev                   # the shape library store (adapters/src/sqlite_library.cpp)
  python3-dev pybind11-dev python3-numpy python3-pytest  # the Python module (adapters/python) and its tests
  python3-dask python3-distributed # python3 -m turnstyle.batch (feature extraction on Dask)
  umockdev libumockdev-dev         # the libusb transport tested against an emulated scanner
  clang libclang-rt-14-dev   # libFuzzer and the sanitizer runtimes for the fuzz build
  g++-aarch64-linux-gnu qemu-user  # the core's aarch64 cross-build, tested under qemu
  chromium fonts-dejavu-core       # the demo report's screenshot test (headless)
)
if [ "${1:-}" = "--bench" ]; then
  packages+=(python3-scipy python3-threadpoolctl time)  # tools/bench/eigs.sh, assignment.sh
  packages+=(linux-perf)  # where the scan path's time goes (docs/benchmarks.md, perf record / report)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "bootstrap: all ${#packages[@]} packages present"
  exit 0
fi
echo "bootstrap: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
