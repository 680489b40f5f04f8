#!/usr/bin/env python3
"""Other poses of real bodies (issue 18): test tooling that bends a limb of a third-party mesh
(CGAL's data set: a man, an armadillo, a camel, ...) at a joint, the way an articulated body moves,
and writes the posed mesh as OFF. Not a product feature: it makes the evaluation set for
"trained on one pose per class, classify the others".

A pose is one or more turns joined by "+", applied in turn; a turn is (axis, side, angle): the limb is the connected part of the mesh beyond the plane that
cuts off the outermost FRACTION of the vertices along principal axis `axis` on side `side`
(+1 / -1), taken as the component that holds the extreme vertex; it is turned by `angle`
degrees about an axis through the joint (the centroid of the limb's vertices nearest the cut),
perpendicular to the limb's direction. The turn is blended in over the first half of the limb
(linear blend of identity and rotation, smoothstep weights), so the rest of the body stays rigid
and only the band around the joint stretches: the deformation is near-isometric, and
`pose_meshes.py` prints how near (the relative change of edge lengths, median and 95th
percentile over every edge; rigid parts are 0).

The principal axes are the rest shape's, so the turns of one pose name the same limbs.

Usage: pose_meshes.py IN.off OUT_PREFIX POSE[,POSE...]   with POSE = AXIS:SIDE:ANGLE[+AXIS:SIDE:ANGLE...]
Writes OUT_PREFIX_pose1.off, OUT_PREFIX_pose2.off, ... one per pose, and prints one line each.
"""
import sys

import numpy as np

FRACTION = 0.1  # the share of the vertices beyond the cut plane


def fail(message):
    sys.exit("pose_meshes: " + message)


def read_off(path):
    """Vertices (n × 3) and triangles (m × 3) of an OFF/COFF file, one element a line (as CGAL's
    files are); polygons are fanned, anything after a face's indices (a colour) is ignored."""
    with open(path, encoding="latin-1") as f:
        lines = [line.split("#", 1)[0].split() for line in f]
    lines = [words for words in lines if words]
    if not lines or lines[0][0] not in ("OFF", "COFF"):
        fail("%s: not an OFF file" % path)
    header = lines[0][1:] if len(lines[0]) > 1 else lines[1]
    first = 1 if len(lines[0]) > 1 else 2
    try:
        nv, nf = int(header[0]), int(header[1])
        vertices = np.array([[float(w) for w in words[:3]] for words in lines[first:first + nv]])
        triangles = []
        for words in lines[first + nv:first + nv + nf]:
            ids = [int(w) for w in words[1:1 + int(words[0])]]
            triangles.extend([ids[0], ids[i], ids[i + 1]] for i in range(1, len(ids) - 1))
    except (ValueError, IndexError) as e:
        fail("%s: malformed: %s" % (path, e))
    if vertices.shape != (nv, 3) or not triangles:
        fail("%s: %d vertices of %d read, %d triangles" % (path, len(vertices), nv, len(triangles)))
    return vertices, np.array(triangles, dtype=np.int64)


def write_off(path, vertices, triangles):
    with open(path, "w", encoding="ascii") as f:
        f.write("OFF\n%d %d 0\n" % (len(vertices), len(triangles)))
        np.savetxt(f, vertices, fmt="%.9g")
        np.savetxt(f, np.hstack([np.full((len(triangles), 1), 3), triangles]), fmt="%d")


def edges_of(triangles):
    e = np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    e.sort(axis=1)
    return np.unique(e, axis=0)


def component_of(seed, inside, edges, n):
    """The vertices reachable from `seed` over edges whose two ends are both `inside`."""
    keep = inside[edges[:, 0]] & inside[edges[:, 1]]
    adjacency = [[] for _ in range(n)]
    for a, b in edges[keep]:
        adjacency[a].append(b)
        adjacency[b].append(a)
    seen = np.zeros(n, dtype=bool)
    seen[seed] = True
    stack = [seed]
    while stack:
        v = stack.pop()
        for w in adjacency[v]:
            if not seen[w]:
                seen[w] = True
                stack.append(w)
    return seen


def rotation(axis, degrees):
    """Rodrigues' rotation matrix about the unit vector `axis`."""
    a = np.radians(degrees)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * (k @ k)


def principal_axes(vertices):
    """The rows: the principal axes of the vertex cloud, largest variance first."""
    return np.linalg.svd(vertices - vertices.mean(axis=0), full_matrices=False)[2]


def turn(vertices, edges, axes, axis_index, side, degrees):
    """The vertices with one limb turned, and the share of the vertices that moved (see the
    module text)."""
    direction = side * axes[axis_index]
    s = (vertices - vertices.mean(axis=0)) @ direction
    cut = np.quantile(s, 1 - FRACTION)
    limb = component_of(int(np.argmax(s)), s >= cut, edges, len(vertices))
    band = 0.5 * (s.max() - cut)
    near_cut = limb & (s <= cut + 0.1 * band)
    joint = vertices[near_cut].mean(axis=0) if near_cut.any() else vertices[limb].min(axis=0)
    turn_axis = np.cross(direction, axes[(axis_index + 1) % 3])
    turn_axis /= np.linalg.norm(turn_axis)
    r = rotation(turn_axis, degrees)
    t = np.clip((s - cut) / band, 0.0, 1.0)
    weight = np.where(limb, t * t * (3 - 2 * t), 0.0)
    turned = (vertices - joint) @ r.T + joint
    posed = vertices + weight[:, None] * (turned - vertices)
    return posed, limb.mean()


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    vertices, triangles = read_off(argv[1])
    edges = edges_of(triangles)
    rest = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    valid = rest > 0
    axes = principal_axes(vertices)
    for number, spec in enumerate(argv[3].split(","), start=1):
        posed, moved = vertices, []
        for step in spec.split("+"):
            try:
                axis_text, side_text, angle_text = step.split(":")
                axis_index, side, degrees = int(axis_text), int(side_text), float(angle_text)
            except ValueError:
                fail("turn %r is not AXIS:SIDE:ANGLE" % step)
            if axis_index not in (0, 1, 2) or side not in (-1, 1):
                fail("turn %r: AXIS is 0, 1 or 2 and SIDE is 1 or -1" % step)
            posed, share = turn(posed, edges, axes, axis_index, side, degrees)
            moved.append("%.0f" % (100 * share))
        length = np.linalg.norm(posed[edges[:, 0]] - posed[edges[:, 1]], axis=1)
        change = np.abs(length[valid] / rest[valid] - 1)
        out = "%s_pose%d.off" % (argv[2], number)
        write_off(out, posed, triangles)
        print("%s: %s, limbs %s %% of the vertices, edge length change median %.4f, p95 %.4f, max %.3f"
              % (out, spec, "/".join(moved), np.median(change), np.quantile(change, 0.95), change.max()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
