#!/usr/bin/env bash
# Unpacks Debian's libopenblas0-pthread into DIR without installing it (so the machine's own
# numpy keeps its BLAS) and prints the library folder to pass as OPENBLAS_DIR to eigs.sh.
# Usage: tools/bench/get_openblas.sh DIR
# --help: this header.
case "${1:-}" in -h|--help) sed -n '2,/^# --help: this header/{/^# --help: this header/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;; esac
set -euo pipefail
dir=$(realpath -m "$1")
mkdir -p "$dir"
cd "$dir"
ls libopenblas0-pthread_*.deb > /dev/null 2>&1 || apt-get download libopenblas0-pthread > /dev/null
dpkg -x libopenblas0-pthread_*.deb root
echo "$dir/root/usr/lib/$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)/openblas-pthread"
