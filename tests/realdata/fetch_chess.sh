#!/usr/bin/env bash
# Real chess pieces made by others, for the real-data evaluation (issue 18): Debian's
# dreamchess-data (themes classic and elements, .dcm meshes, GPL-3+) and brutalchess (.obj, GPL-2+),
# downloaded with apt-get and unpacked with dpkg -x into OUT, the .dcm files converted to OBJ
# (dcm_to_obj.py), and OUT/manifest.csv written: 3 sets × the thesis's 5 functions (pawn, rook,
# bishop, queen, king; the knights are converted but left out of the manifest). Nothing of these
# packages is committed to the repository. Usage: tests/realdata/fetch_chess.sh OUT
# Note: dreamchess's classic and elements themes share their geometry (identical positions for
# every piece but the bishop; they differ in texture coordinates), so as shapes they are one
# style, not two.
set -euo pipefail
out=${1:?usage: fetch_chess.sh OUT}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
debs=$(mktemp -d)
trap 'rm -rf "$debs"' EXIT
chmod 777 "$debs"  # apt-get download runs as _apt where it can
# Versions pinned: the bounds of the real-data CTests were measured on these (Debian 12).
(cd "$debs" && apt-get download dreamchess-data=0.3.0-2 brutalchess=0.5.2+dfsg-8 >/dev/null)
for d in "$debs"/*.deb; do dpkg -x "$d" "$debs/x"; done
pieces="$debs/x/usr/share/games/dreamchess/pieces"
models="$debs/x/usr/share/games/brutalchess/models"
functions=(pawn rook bishop queen king)
echo "path,style,function" > "$out/manifest.csv"
for theme in classic elements; do
  for f in "${functions[@]}" knight; do
    python3 "$here/dcm_to_obj.py" "$pieces/$theme/$f.dcm" "$out/dreamchess_${theme}_$f.obj" >/dev/null
  done
  for f in "${functions[@]}"; do echo "dreamchess_${theme}_$f.obj,dreamchess_$theme,$f" >> "$out/manifest.csv"; done
done
for f in "${functions[@]}" knight; do cp "$models/$f.obj" "$out/brutalchess_$f.obj"; done
for f in "${functions[@]}"; do echo "brutalchess_$f.obj,brutalchess,$f" >> "$out/manifest.csv"; done
cp "$debs/x/usr/share/doc/dreamchess-data/copyright" "$out/COPYRIGHT.dreamchess-data"
cp "$debs/x/usr/share/doc/brutalchess/copyright" "$out/COPYRIGHT.brutalchess"
echo "fetch_chess: $(($(wc -l < "$out/manifest.csv") - 1)) pieces in $out/manifest.csv"
