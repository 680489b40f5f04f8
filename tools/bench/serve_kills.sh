#!/usr/bin/env bash
# Crash safety, the full count (issue 20): `turnstyle serve --link-fd` SIGKILLed at random points
# KILLS times (default 100; CI's test runs 20) while a scanner on a socket streams scans; prints
# the kills, the acknowledged scans checked after them, and any scan lost (there must be none).
# Usage: tools/bench/serve_kills.sh BUILD_DIR [KILLS]
# --help: this header.
case "${1:-}" in -h|--help) sed -n '2,/^# --help: this header/{/^# --help: this header/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;; esac
set -euo pipefail
build=$1; kills=${2:-100}
SECONDS=0
TURNSTYLE_SERVE_KILLS=$kills "$build/tests/test_serve_crash" --success=false 2>&1 | grep -E "MESSAGE|ERROR|test cases|assertions"
echo "wall ${SECONDS} s for $kills kills"
