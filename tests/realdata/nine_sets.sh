#!/usr/bin/env bash
# The nine real chess sets as one data folder for `turnstyle experiment chess`: the four Debian
# sets fetch_chess.sh converted (DEBIAN_DIR) and the five of tests/fixtures/real/chess (SHARED_DIR),
# pawn, rook, bishop, queen and king of each. Writes OUT/manifest.csv with absolute paths; no
# mesh is copied.
# Usage: tests/realdata/nine_sets.sh OUT DEBIAN_DIR SHARED_DIR
set -euo pipefail
out=${1:?usage: nine_sets.sh OUT DEBIAN_DIR SHARED_DIR}
debian=$(cd "${2:?usage: nine_sets.sh OUT DEBIAN_DIR SHARED_DIR}" && pwd)
shared=$(cd "${3:?usage: nine_sets.sh OUT DEBIAN_DIR SHARED_DIR}" && pwd)
mkdir -p "$out"
{
  echo "path,style,function"
  tail -n +2 "$debian/manifest.csv" | sed "s|^|$debian/|"
  tail -n +2 "$shared/manifest.csv" | sed "s|^|$shared/|"
} > "$out/manifest.csv"
sets=$(tail -n +2 "$out/manifest.csv" | cut -d, -f2 | sort -u | wc -l)
[ "$sets" = 9 ] || { echo "nine_sets: $sets sets, not 9" >&2; exit 1; }
echo "nine_sets: $(($(wc -l < "$out/manifest.csv") - 1)) pieces of $sets sets in $out/manifest.csv"
