#!/usr/bin/env python3
"""Converts a DreamChess .dcm piece mesh (Debian's dreamchess-data) to Wavefront OBJ: test
tooling for the real-data evaluation, not a product format. Usage: dcm_to_obj.py IN.dcm OUT.obj

The format, as the files are laid out: "DCM 0100", the vertex count n, then one number a line:
3n positions, 3n normals, 2n texture coordinates, the group count, and per group a kind (STRIP or
TRIANGLES), an index count and that many vertex indices. Strips alternate their winding;
degenerate triangles (two equal indices) are dropped. Anything else is refused."""
import sys


def fail(message):
    sys.exit("dcm_to_obj: " + message)


def read_dcm(path):
    words = open(path, encoding="ascii").read().split("\n")
    words = [w.strip() for w in words if w.strip()]
    if not words or words[0] != "DCM 0100":
        fail("%s: not a DCM 0100 file" % path)
    pos = 1

    def take(count, kind=float):
        nonlocal pos
        if pos + count > len(words):
            fail("%s: truncated at line %d" % (path, pos + 1))
        try:
            values = [kind(w) for w in words[pos:pos + count]]
        except ValueError as e:
            fail("%s: line %d: %s" % (path, pos + 1, e))
        pos += count
        return values

    n = take(1, int)[0]
    if n <= 0 or n > 10_000_000:
        fail("%s: vertex count %d" % (path, n))
    xyz = take(3 * n)
    take(3 * n)  # normals
    take(2 * n)  # texture coordinates
    groups = take(1, int)[0]
    triangles = []
    for _ in range(groups):
        if pos >= len(words):
            fail("%s: truncated in the groups" % path)
        kind = words[pos]
        pos += 1
        count = take(1, int)[0]
        idx = take(count, int)
        if any(i < 0 or i >= n for i in idx):
            fail("%s: index out of range in a %s group" % (path, kind))
        if kind == "STRIP":
            tris = [(idx[i + 1], idx[i], idx[i + 2]) if i % 2 else (idx[i], idx[i + 1], idx[i + 2]) for i in range(count - 2)]
        elif kind == "TRIANGLES":
            if count % 3:
                fail("%s: a TRIANGLES group of %d indices" % (path, count))
            tris = [tuple(idx[i:i + 3]) for i in range(0, count, 3)]
        else:
            fail("%s: unknown group kind %r" % (path, kind))
        triangles += [t for t in tris if len(set(t)) == 3]
    if pos != len(words):
        fail("%s: %d unread values at the end" % (path, len(words) - pos))
    return [xyz[3 * i:3 * i + 3] for i in range(n)], triangles


def main():
    if len(sys.argv) != 3:
        fail("usage: dcm_to_obj.py IN.dcm OUT.obj")
    vertices, triangles = read_dcm(sys.argv[1])
    with open(sys.argv[2], "w", encoding="ascii") as out:
        out.write("# converted from %s by tests/realdata/dcm_to_obj.py\n" % sys.argv[1].split("/")[-1])
        for v in vertices:
            out.write("v %r %r %r\n" % tuple(v))
        for t in triangles:
            out.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))
    print("%s: %d vertices, %d triangles" % (sys.argv[2], len(vertices), len(triangles)))


main()
