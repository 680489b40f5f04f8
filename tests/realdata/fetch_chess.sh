#!/usr/bin/env bash
# Real chess pieces made by others, for the real-data evaluation (issue 18), from four Debian
# packages downloaded with apt-get and unpacked with dpkg -x (nothing of them is committed):
#   dreamchess-data  DreamChess's `classic` theme, .dcm meshes (GPL-3+), converted by dcm_to_obj.py
#   brutalchess      BrutalChess's .obj pieces (GPL-2+), Y up, two parts per piece
#   povray-examples  Ingo Janssen's glass chess pieces (glasschess/chesspiece1.inc, CC BY-SA 3.0):
#                    POV-Ray lathes revolved into meshes by pov_lathe_to_obj.py, without the CSG
#                    cuts around them (rook crenels, bishop slit, king slots); and Ville Saari's
#                    set (advanced/chess2.pov, 1991, POV-Ray 3.7 distribution licence): CSG of
#                    spheres, planes, cylinders and quadrics, meshed by pov_csg_to_obj.py on one
#                    0.25-unit grid for the whole set (pieces 8.5 to 13.5 units tall)
#   povray-includes  shapes_old.inc (CC BY-SA 3.0): the quadrics chess2.pov's pieces are made of
# OUT/manifest.csv: these 4 sets × the thesis's 5 functions (pawn, rook, bishop, queen, king).
# OUT/knights/manifest.csv: the three sets that have a knight (DreamChess, BrutalChess, Saari) ×
# the 6 functions, the knight being the one piece no set makes as a surface of revolution.
# DreamChess's `elements` theme is left out: its vertex positions equal `classic`'s for every
# piece but the bishop (the themes differ in texture), so as shapes it is the same set again.
# Usage: tests/realdata/fetch_chess.sh OUT [PYTHON]   (PYTHON: an interpreter with NumPy, python3 by default)
set -euo pipefail
out=${1:?usage: fetch_chess.sh OUT [PYTHON]}
python=${2:-python3}
"$python" -c "import numpy" 2>/dev/null ||
  { echo "fetch_chess: $python has no NumPy (pov_csg_to_obj.py needs it; tools/bootstrap.sh installs python3-numpy)" >&2; exit 1; }
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
debs=$(mktemp -d)
trap 'rm -rf "$debs"' EXIT
"$here/unpack_debs.sh" "$debs" dreamchess-data=0.3.0-2 brutalchess=0.5.2+dfsg-8 povray-examples=1:3.7.0.10-2 \
  povray-includes=1:3.7.0.10-2
pieces="$debs/x/usr/share/games/dreamchess/pieces/classic"
models="$debs/x/usr/share/games/brutalchess/models"
lathes="$debs/x/usr/share/doc/povray/examples/advanced/glasschess/chesspiece1.inc"
saari="$debs/x/usr/share/doc/povray/examples/advanced/chess2.pov"
quadrics="$debs/x/usr/share/povray-3.7/include/shapes_old.inc"
functions=(pawn rook bishop queen king)
declare -A pov_name=([pawn]=Pion [rook]=Toren [bishop]=Loper [queen]=Dame [king]=Koning)
echo "path,style,function" > "$out/manifest.csv"
for f in "${functions[@]}"; do
  "$python" "$here/dcm_to_obj.py" "$pieces/$f.dcm" "$out/dreamchess_$f.obj" >/dev/null
  echo "dreamchess_$f.obj,dreamchess,$f" >> "$out/manifest.csv"
done
for f in "${functions[@]}"; do
  cp "$models/$f.obj" "$out/brutalchess_$f.obj"
  echo "brutalchess_$f.obj,brutalchess,$f" >> "$out/manifest.csv"
done
for f in "${functions[@]}"; do
  "$python" "$here/pov_lathe_to_obj.py" "$lathes" "${pov_name[$f]}" "$out/glasschess_$f.obj" >/dev/null
  echo "glasschess_$f.obj,glasschess,$f" >> "$out/manifest.csv"
done
for f in "${functions[@]}" knight; do
  "$python" "$here/pov_csg_to_obj.py" "$saari" "${f^}" "$out/saari_$f.obj" --include "$quadrics" --step 0.25 >/dev/null
done
for f in "${functions[@]}"; do echo "saari_$f.obj,saari,$f" >> "$out/manifest.csv"; done
# The knights' manifest: every function of the three sets with a knight.
"$python" "$here/dcm_to_obj.py" "$pieces/knight.dcm" "$out/dreamchess_knight.obj" >/dev/null
cp "$models/knight.obj" "$out/brutalchess_knight.obj"
mkdir -p "$out/knights"
echo "path,style,function" > "$out/knights/manifest.csv"
for s in dreamchess brutalchess saari; do
  for f in "${functions[@]}" knight; do echo "../${s}_$f.obj,$s,$f" >> "$out/knights/manifest.csv"; done
done
cp "$debs/x/usr/share/doc/dreamchess-data/copyright" "$out/COPYRIGHT.dreamchess-data"
cp "$debs/x/usr/share/doc/brutalchess/copyright" "$out/COPYRIGHT.brutalchess"
cp "$debs/x/usr/share/doc/povray-examples/copyright" "$out/COPYRIGHT.povray-examples" 2>/dev/null ||
  head -3 "$lathes" > "$out/COPYRIGHT.povray-examples"
head -2 "$saari" > "$out/COPYRIGHT.povray-chess2"
echo "fetch_chess: $(($(wc -l < "$out/manifest.csv") - 1)) pieces in $out/manifest.csv," \
  "$(($(wc -l < "$out/knights/manifest.csv") - 1)) in $out/knights/manifest.csv"
