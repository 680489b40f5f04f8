#!/usr/bin/env bash
# Real bodies in other poses, for the pose evaluation (issue 18): sixteen animal and human meshes
# of CGAL's data set (Debian's libcgal-demo, data/meshes/*.off; downloaded with apt-get and
# unpacked with dpkg -x, nothing of them is committed), each in its own rest pose and in three
# other poses made by pose_meshes.py (limbs turned at a joint, 2–3 turns of 30–40° per pose,
# near-isometric away from the joints: it prints the edge-length change of every pose).
# OUT/rest.csv: the rest poses, style "rest", function the body; OUT/poses.csv: the other poses,
# style the pose's name, function the body.
# Usage: tests/realdata/fetch_poses.sh OUT [PYTHON]   (PYTHON: an interpreter with NumPy, python3 by default)
set -euo pipefail
out=${1:?usage: fetch_poses.sh OUT [PYTHON]}
python=${2:-python3}
"$python" -c "import numpy" 2>/dev/null ||
  { echo "fetch_poses: $python has no NumPy (pose_meshes.py needs it; tools/bootstrap.sh installs python3-numpy)" >&2; exit 1; }
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
debs=$(mktemp -d)
trap 'rm -rf "$debs"' EXIT
"$here/unpack_debs.sh" "$debs" libcgal-demo=5.5.1-2
bodies=(armadillo bear bull camel cow diplodocus dino elephant elk hand homer lion man mannequin-devil pig triceratops)
tar xzf "$debs/x/usr/share/doc/libcgal-dev/data.tar.gz" -C "$debs" $(printf 'data/meshes/%s.off ' "${bodies[@]}")
# The poses: turns AXIS:SIDE:ANGLE of the limbs at either end of the principal axes.
poses="0:1:40+0:-1:-30,1:1:40+1:-1:-35+2:1:30,0:1:-35+1:-1:40+2:-1:-30"
echo "path,style,function" > "$out/rest.csv"
echo "path,style,function" > "$out/poses.csv"
: > "$out/poses.log"
for b in "${bodies[@]}"; do
  cp "$debs/data/meshes/$b.off" "$out/$b.off"
  echo "$b.off,rest,$b" >> "$out/rest.csv"
  "$python" "$here/pose_meshes.py" "$out/$b.off" "$out/$b" "$poses" >> "$out/poses.log"
  for p in 1 2 3; do echo "${b}_pose$p.off,pose$p,$b" >> "$out/poses.csv"; done
done
echo "fetch_poses: ${#bodies[@]} bodies, $(($(wc -l < "$out/poses.csv") - 1)) poses in $out (edge-length changes in poses.log)"
