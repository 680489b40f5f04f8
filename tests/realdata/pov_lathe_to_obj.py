#!/usr/bin/env python3
"""Test-data tooling (issue 18), not a product format: one `lathe { cubic_spline ... }` of a
POV-Ray include file (e.g. povray-examples' glasschess/chesspiece1.inc, Ingo Janssen's chess
pieces, CC BY-SA 3.0) revolved into a triangle mesh, written as OBJ (Y up, as POV-Ray has it).

Usage: pov_lathe_to_obj.py INCLUDE NAME OUT.obj [--segments 64] [--steps 4]

Only the lathe is converted: a CSG `difference` around it (the rook's crenels, the bishop's
slit, the king's slots) is left out and reported. The cubic_spline is POV-Ray's: the first and
last points only steer the ends, the curve runs through the others, each span a uniform
Catmull-Rom cubic. The profile runs from the axis to the axis, so the surface is closed.
"""
import math
import re
import sys


def parse_lathe(text, name):
    m = re.search(r"#declare\s+" + re.escape(name) + r"\s*=", text)
    if not m:
        raise SystemExit(f"{name}: no #declare {name} in the include")
    body = text[m.end():]
    nxt = re.search(r"#declare\s", body)
    block = body[: nxt.start()] if nxt else body
    lathe = re.search(r"lathe\s*{\s*cubic_spline\s*(\d+)\s*,(.*?)}", block, re.S)
    if not lathe:
        raise SystemExit(f"{name}: no 'lathe {{ cubic_spline' in its declaration")
    count = int(lathe.group(1))
    inner = lathe.group(2)
    points = [(float(a), float(b)) for a, b in re.findall(r"<\s*([-0-9.eE+]+)\s*,\s*([-0-9.eE+]+)\s*>", inner)]
    if len(points) != count or count < 4:
        raise SystemExit(f"{name}: lathe declares {count} points, {len(points)} found")
    scale = re.search(r"scale\s+([0-9.]+)\s*$", inner.strip(), re.S) or re.search(r"scale\s+([0-9.]+)", inner)
    s = float(scale.group(1)) if scale else 1.0
    csg = block.lstrip().startswith("difference") or block.lstrip().startswith("union")
    return [(r * s, y * s) for r, y in points], csg


def catmull_rom(points, steps):
    out = []
    for i in range(1, len(points) - 2):
        p0, p1, p2, p3 = points[i - 1], points[i], points[i + 1], points[i + 2]
        for k in range(steps):
            t = k / steps
            out.append(tuple(0.5 * (2 * b + (-a + c) * t + (2 * a - 5 * b + 4 * c - d) * t * t + (-a + 3 * b - 3 * c + d) * t ** 3)
                             for a, b, c, d in zip(p0, p1, p2, p3)))
    out.append(points[-2])
    dedup = []
    for r, y in out:
        r = max(r, 0.0)
        if not dedup or math.hypot(r - dedup[-1][0], y - dedup[-1][1]) > 1e-9:
            dedup.append((r, y))
    return dedup


def revolve(profile, segments):
    eps = 1e-9
    vertices, faces, rings = [], [], []
    for r, y in profile:
        if r <= eps:
            rings.append([len(vertices)])
            vertices.append((0.0, y, 0.0))
        else:
            rings.append(list(range(len(vertices), len(vertices) + segments)))
            for j in range(segments):
                a = 2 * math.pi * j / segments
                vertices.append((r * math.cos(a), y, r * math.sin(a)))
    for lo, hi in zip(rings, rings[1:]):
        if len(lo) == 1 and len(hi) == 1:
            continue
        for j in range(segments):
            k = (j + 1) % segments
            if len(lo) == 1:
                faces.append((lo[0], hi[k], hi[j]))
            elif len(hi) == 1:
                faces.append((lo[j], lo[k], hi[0]))
            else:
                faces.append((lo[j], lo[k], hi[k]))
                faces.append((lo[j], hi[k], hi[j]))
    return vertices, faces


def main(argv):
    args = [a for a in argv[1:] if not a.startswith("--")]
    opts = dict(zip(argv[1:], argv[2:]))
    if len(args) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    include, name, out = args[0], args[1], args[2]
    segments = int(opts.get("--segments", 64))
    steps = int(opts.get("--steps", 4))
    with open(include, encoding="latin-1") as f:
        points, csg = parse_lathe(f.read(), name)
    profile = catmull_rom(points, steps)
    if profile[0][0] > 1e-9 or profile[-1][0] > 1e-9:
        raise SystemExit(f"{name}: the profile does not start and end on the axis")
    vertices, faces = revolve(profile, segments)
    with open(out, "w") as f:
        f.write(f"# {name} from {include.split('/')[-1]}: lathe revolved ({segments} segments)\n")
        for x, y, z in vertices:
            f.write(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        for a, b, c in faces:
            f.write(f"f {a + 1} {b + 1} {c + 1}\n")
    note = " (CSG around the lathe left out)" if csg else ""
    print(f"{name}: {len(points)} spline points, {len(vertices)} vertices, {len(faces)} faces{note}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
