#!/usr/bin/env bash
# Real chess pieces made by others, for the real-data evaluation (issue 18), from three Debian
# packages downloaded with apt-get and unpacked with dpkg -x (nothing of them is committed):
#   dreamchess-data  DreamChess's `classic` theme, .dcm meshes (GPL-3+), converted by dcm_to_obj.py
#   brutalchess      BrutalChess's .obj pieces (GPL-2+), Y up, two parts per piece
#   povray-examples  Ingo Janssen's glass chess pieces (glasschess/chesspiece1.inc, CC BY-SA 3.0):
#                    POV-Ray lathes revolved into meshes by pov_lathe_to_obj.py, without the CSG
#                    cuts around them (rook crenels, bishop slit, king slots)
# OUT/manifest.csv: these 3 sets × the thesis's 5 functions (pawn, rook, bishop, queen, king).
# DreamChess's `elements` theme is left out: its vertex positions equal `classic`'s for every
# piece but the bishop (the themes differ in texture), so as shapes it is the same set again.
# Usage: tests/realdata/fetch_chess.sh OUT
set -euo pipefail
out=${1:?usage: fetch_chess.sh OUT}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
debs=$(mktemp -d)
trap 'rm -rf "$debs"' EXIT
"$here/unpack_debs.sh" "$debs" dreamchess-data=0.3.0-2 brutalchess=0.5.2+dfsg-8 povray-examples=1:3.7.0.10-2
pieces="$debs/x/usr/share/games/dreamchess/pieces/classic"
models="$debs/x/usr/share/games/brutalchess/models"
lathes="$debs/x/usr/share/doc/povray/examples/advanced/glasschess/chesspiece1.inc"
functions=(pawn rook bishop queen king)
declare -A pov_name=([pawn]=Pion [rook]=Toren [bishop]=Loper [queen]=Dame [king]=Koning)
echo "path,style,function" > "$out/manifest.csv"
for f in "${functions[@]}"; do
  python3 "$here/dcm_to_obj.py" "$pieces/$f.dcm" "$out/dreamchess_$f.obj" >/dev/null
  echo "dreamchess_$f.obj,dreamchess,$f" >> "$out/manifest.csv"
done
for f in "${functions[@]}"; do
  cp "$models/$f.obj" "$out/brutalchess_$f.obj"
  echo "brutalchess_$f.obj,brutalchess,$f" >> "$out/manifest.csv"
done
for f in "${functions[@]}"; do
  python3 "$here/pov_lathe_to_obj.py" "$lathes" "${pov_name[$f]}" "$out/glasschess_$f.obj" >/dev/null
  echo "glasschess_$f.obj,glasschess,$f" >> "$out/manifest.csv"
done
cp "$debs/x/usr/share/doc/dreamchess-data/copyright" "$out/COPYRIGHT.dreamchess-data"
cp "$debs/x/usr/share/doc/brutalchess/copyright" "$out/COPYRIGHT.brutalchess"
cp "$debs/x/usr/share/doc/povray-examples/copyright" "$out/COPYRIGHT.povray-examples" 2>/dev/null ||
  head -3 "$lathes" > "$out/COPYRIGHT.povray-examples"
echo "fetch_chess: $(($(wc -l < "$out/manifest.csv") - 1)) pieces in $out/manifest.csv"
