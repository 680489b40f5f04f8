#!/usr/bin/env python3
"""Test-data tooling (issue 18), not a product format: one declared CSG object of a POV-Ray scene
(e.g. povray-examples' advanced/chess2.pov, Ville Saari's chess set of 1991, POV-Ray 3.7
distribution licence) turned into a closed triangle mesh, written as OBJ (Y up, as POV-Ray has
it). The solid is sampled on a regular grid and its surface extracted by marching tetrahedra,
the way a scanner's reconstruction software meshes a volume: small, often thin triangles, no
feature edges kept.

Usage: pov_csg_to_obj.py SCENE NAME OUT.obj [--include FILE]... [--step S | --cells N]

--step is the grid spacing in the scene's units (one spacing for every piece of a set, as a
scanner's resolution is); --cells N (default 80) spaces N cells along the solid's longest side.

The scene language is read as far as these pieces need it: `#declare NAME = <object>`;
objects `union`, `merge`, `intersection`, `difference`, `object { NAME ... }`, `sphere`,
`plane`, `cylinder` (capped), `box`, `quadric` (e.g. shapes_old.inc's Cylinder_Y, Hyperboloid_Y,
QCone_Y, read from the --include files); the modifiers `translate`, `rotate` (x, then y, then z,
degrees), `scale`, `inverse`; textures, pigments, finishes and the like are skipped. Anything
else (a `clipped_by`, a `matrix`, a primitive not listed) stops the conversion with its name,
rather than meshing something other than the author's solid.

A POV-Ray solid is the set where its function is negative: below a plane's normal, inside a
sphere, where a quadric's polynomial is < 0. Each primitive gives a signed value that is a
distance, or for a quadric the polynomial over its gradient's length (a first-order distance);
union is the minimum, intersection the maximum, inverse the negation, difference A ∩ ¬B.
"""
import math
import re
import sys

import numpy as np

OBJECTS = {"union", "merge", "intersection", "difference", "object", "sphere", "plane",
           "cylinder", "box", "quadric"}
SKIPPED_BLOCKS = {"pigment", "texture", "finish", "normal", "interior", "material", "photons",
                  "bounded_by", "radiosity", "interior_texture"}
SKIPPED_WORDS = {"no_shadow", "no_image", "no_reflection", "hollow", "sturm", "double_illuminate"}


def tokenize(text):
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    return re.findall(r"#\w+|\"[^\"]*\"|\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|\w+|[{}<>,+\-*/();=]", text)


class Node:
    """A solid: kind, parameters, children, its own transform (local -> parent), inverted or not."""

    def __init__(self, kind, params=None, children=None):
        self.kind, self.params, self.children = kind, params or {}, children or []
        self.matrix = np.eye(4)
        self.inverted = False


def rotation(degrees):
    out = np.eye(4)
    for axis, angle in enumerate(degrees):
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        r = np.eye(4)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        out = r @ out
    return out


class Parser:
    def __init__(self, tokens, declared):
        self.tokens, self.pos, self.declared = tokens, 0, declared

    def peek(self, k=0):
        return self.tokens[self.pos + k] if self.pos + k < len(self.tokens) else None

    def take(self, expected=None):
        token = self.peek()
        if token is None or (expected is not None and token != expected):
            raise SystemExit(f"parse error: expected {expected!r}, found {token!r} at token {self.pos}")
        self.pos += 1
        return token

    def skip_block(self):
        self.take("{")
        depth = 1
        while depth:
            token = self.take()
            depth += token == "{"
            depth -= token == "}"

    # Expressions: numbers, <vectors>, x/y/z, + - * /, parentheses.
    def expression(self):
        value = self.term()
        while self.peek() in ("+", "-"):
            op = self.take()
            rhs = self.term()
            value = value + rhs if op == "+" else value - rhs
        return value

    def term(self):
        value = self.factor()
        while self.peek() in ("*", "/"):
            op = self.take()
            rhs = self.factor()
            value = value * rhs if op == "*" else value / rhs
        return value

    def factor(self):
        token = self.take()
        if token == "-":
            return -self.factor()
        if token == "+":
            return self.factor()
        if token == "(":
            value = self.expression()
            self.take(")")
            return value
        if token == "<":
            parts = [self.expression()]
            while self.peek() == ",":
                self.take()
                parts.append(self.expression())
            self.take(">")
            return np.array([float(p) for p in parts])
        if token in ("x", "y", "z"):
            return np.eye(3)[["x", "y", "z"].index(token)]
        if re.fullmatch(r"\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?", token):
            return float(token)
        raise SystemExit(f"parse error: unsupported expression term {token!r}")

    def vector(self):
        value = self.expression()
        return np.full(3, value) if np.isscalar(value) else np.asarray(value, dtype=float)

    def comma(self):
        if self.peek() == ",":
            self.take()

    def modifiers(self, node, allow_children=False):
        """Reads modifiers (and, for CSG, child objects) up to the closing brace."""
        while self.peek() != "}":
            token = self.peek()
            if allow_children and token in OBJECTS:
                node.children.append(self.object())
            elif token == "translate":
                self.take()
                t = np.eye(4)
                t[:3, 3] = self.vector()
                node.matrix = t @ node.matrix
            elif token == "rotate":
                self.take()
                node.matrix = rotation(self.vector()) @ node.matrix
            elif token == "scale":
                self.take()
                s = self.vector()
                if np.any(s == 0):
                    raise SystemExit("a zero scale")
                node.matrix = np.diag([*s, 1.0]) @ node.matrix
            elif token == "inverse":
                self.take()
                node.inverted = not node.inverted
            elif token in SKIPPED_BLOCKS:
                self.take()
                if self.peek() == "{":
                    self.skip_block()
                else:
                    self.take()
            elif token in SKIPPED_WORDS or token == "open" and node.kind == "cylinder":
                self.take()  # an open cylinder is still a solid in CSG: nothing to record
            elif token == "#declare":
                self.declaration()
            else:
                raise SystemExit(f"unsupported modifier or object {token!r} in a {node.kind}")
        self.take("}")
        return node

    def object(self):
        kind = self.take()
        self.take("{")
        if kind == "object":
            name = self.take()
            if name in OBJECTS:  # object { sphere { ... } ... }
                self.pos -= 1
                child = self.object()
            elif name in self.declared:
                child = self.declared[name]
                if isinstance(child, str):
                    raise SystemExit(child)
            else:
                raise SystemExit(f"object {{ {name} }}: {name} is not a declared solid")
            return self.modifiers(Node("object", children=[child]))
        node = Node(kind)
        if kind == "sphere":
            node.params = {"center": self.vector()}
            self.comma()
            node.params["radius"] = float(self.expression())
        elif kind == "plane":
            node.params = {"normal": self.vector()}
            self.comma()
            node.params["distance"] = float(self.expression())
        elif kind == "cylinder":
            node.params = {"a": self.vector()}
            self.comma()
            node.params["b"] = self.vector()
            self.comma()
            node.params["radius"] = float(self.expression())
        elif kind == "box":
            node.params = {"lo": self.vector()}
            self.comma()
            node.params["hi"] = self.vector()
        elif kind == "quadric":
            vectors = [self.vector()]
            for _ in range(2):
                self.comma()
                vectors.append(self.vector())
            self.comma()
            node.params = {"coefficients": vectors, "constant": float(self.expression())}
        return self.modifiers(node, allow_children=kind in ("union", "merge", "intersection", "difference"))

    def declaration(self):
        self.take("#declare")
        name = self.take()
        self.take("=")
        if self.peek() in OBJECTS:
            start = self.pos
            try:
                self.declared[name] = self.object()
            except SystemExit as error:  # kept as the reason, should the solid be asked for
                self.declared[name] = f"{name}: {error}"
                self.pos = start + 1
                self.skip_block()
            return
        # Not a solid (a number, a texture, a colour): skip it.
        while self.peek() is not None and self.peek() not in (";", "#declare"):
            if self.peek() == "{":
                self.skip_block()
                if self.peek() != ";":
                    return
            else:
                self.take()
        if self.peek() == ";":
            self.take()

    def run(self):
        while self.peek() is not None:
            if self.peek() == "#declare":
                self.declaration()
            else:
                self.take()
        return self.declared


def evaluate(node, points):
    """The solid's signed value at world points (N x 3): negative inside."""
    inverse = np.linalg.inv(node.matrix)
    local = points @ inverse[:3, :3].T + inverse[:3, 3]
    scale = np.linalg.svd(node.matrix[:3, :3], compute_uv=False).min()
    p = node.params
    if node.kind == "sphere":
        value = np.linalg.norm(local - p["center"], axis=1) - p["radius"]
    elif node.kind == "plane":
        n = p["normal"] / np.linalg.norm(p["normal"])
        value = local @ n - p["distance"]
    elif node.kind == "cylinder":
        axis = p["b"] - p["a"]
        length = np.linalg.norm(axis)
        axis = axis / length
        t = (local - p["a"]) @ axis
        radial = np.linalg.norm(local - p["a"] - np.outer(t, axis), axis=1) - p["radius"]
        value = np.maximum(radial, np.maximum(-t, t - length))
    elif node.kind == "box":
        lo, hi = np.minimum(p["lo"], p["hi"]), np.maximum(p["lo"], p["hi"])
        value = np.max(np.maximum(lo - local, local - hi), axis=1)
    elif node.kind == "quadric":
        (a, b, c), (d, e, f), (g, h, i) = p["coefficients"]
        X, Y, Z = local[:, 0], local[:, 1], local[:, 2]
        poly = a * X * X + b * Y * Y + c * Z * Z + d * X * Y + e * X * Z + f * Y * Z + g * X + h * Y + i * Z + p["constant"]
        grad = np.stack([2 * a * X + d * Y + e * Z + g, 2 * b * Y + d * X + f * Z + h, 2 * c * Z + e * X + f * Y + i], axis=1)
        value = poly / np.maximum(np.linalg.norm(grad, axis=1), 1e-6)
    elif node.kind == "object":
        value = evaluate(node.children[0], local)
    else:
        if not node.children:
            raise SystemExit(f"an empty {node.kind}")
        values = [evaluate(child, local) for child in node.children]
        if node.kind in ("union", "merge"):
            value = np.minimum.reduce(values)
        elif node.kind == "intersection":
            value = np.maximum.reduce(values)
        else:  # difference: the first minus the union of the rest
            value = np.maximum(values[0], -np.minimum.reduce(values[1:])) if len(values) > 1 else values[0]
    value = value * scale
    return -value if node.inverted else value


# The six tetrahedra of a cube around its 000-111 diagonal (corner index = 4x + 2y + z); every
# cube splits its faces along the same diagonals, so neighbouring tetrahedra share their faces.
CUBE_TETRAHEDRA = [(0, 4, 6, 7), (0, 4, 5, 7), (0, 2, 6, 7), (0, 2, 3, 7), (0, 1, 5, 7), (0, 1, 3, 7)]


def marching_tetrahedra(field, origin, step):
    """Closed triangle mesh of the zero level of a grid field (negative inside)."""
    nx, ny, nz = field.shape
    flat = field.ravel()
    ids = np.arange(flat.size).reshape(field.shape)
    corners = np.stack([ids[i:nx - 1 + i, j:ny - 1 + j, k:nz - 1 + k].ravel()
                        for i in (0, 1) for j in (0, 1) for k in (0, 1)], axis=1)
    inside = flat[corners] < 0
    mixed = inside.any(axis=1) & ~inside.all(axis=1)
    corners = corners[mixed]
    tets = corners[:, np.array(CUBE_TETRAHEDRA)].reshape(-1, 4)
    coords = np.stack(np.unravel_index(np.arange(flat.size), field.shape), axis=1) * step + origin
    inside = flat[tets] < 0
    count = inside.sum(axis=1)
    # Each triangle: its three crossing edges, a grid vertex beside it and whether that vertex
    # is outside (the triangle's normal must point towards it) or inside (away from it).
    triangles = []
    for n in (1, 3):  # one vertex apart from the others: one triangle on its three edges
        lone = inside[count == n] if n == 1 else ~inside[count == n]
        t = np.take_along_axis(tets[count == n], np.argsort(~lone, axis=1, kind="stable"), axis=1)
        triangles.append((t[:, [0, 0, 0, 1, 2, 3]].reshape(-1, 2, 3).transpose(0, 2, 1), t[:, 0], n == 3))
    # Two inside, two outside: a quad on the four crossing edges (a cycle), as two triangles.
    t = np.take_along_axis(tets[count == 2], np.argsort(~inside[count == 2], axis=1, kind="stable"), axis=1)
    quad = np.stack([t[:, [0, 2]], t[:, [0, 3]], t[:, [1, 3]], t[:, [1, 2]]], axis=1)
    triangles.append((quad[:, [0, 1, 2]], t[:, 0], False))
    triangles.append((quad[:, [0, 2, 3]], t[:, 0], False))
    all_edges = np.concatenate([e for e, _, _ in triangles]).reshape(-1, 2)
    lo, hi = np.minimum(all_edges[:, 0], all_edges[:, 1]), np.maximum(all_edges[:, 0], all_edges[:, 1])
    keys, vertex_of_edge = np.unique(lo.astype(np.int64) * flat.size + hi, return_inverse=True)
    a, b = keys // flat.size, keys % flat.size
    fa, fb = flat[a], flat[b]
    w = (fa / (fa - fb))[:, None]
    vertices = coords[a] * (1 - w) + coords[b] * w
    faces = vertex_of_edge.reshape(-1, 3)
    # Orient every triangle outward: its normal points away from a grid vertex inside
    # (or towards one outside, for the triangles around an outside vertex).
    ref = np.concatenate([v for _, v, _ in triangles])
    ref_outside = np.concatenate([np.full(len(v), o) for _, v, o in triangles])
    p0, p1, p2 = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    normal = np.cross(p1 - p0, p2 - p0)
    towards_ref = np.einsum("ij,ij->i", normal, coords[ref] - p0) > 0
    flip = towards_ref != ref_outside
    faces[flip] = faces[flip][:, [0, 2, 1]]
    return vertices, faces


def sample(node, lo, hi, step):
    shape = np.maximum(np.ceil((hi - lo) / step).astype(int) + 1, 2)
    axes = [lo[d] + step * np.arange(shape[d]) for d in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    values = np.concatenate([evaluate(node, chunk) for chunk in np.array_split(grid, max(1, len(grid) // 200000))])
    return values.reshape(shape)


def main(argv):
    args, includes, cells, step, i = [], [], 80, None, 1
    while i < len(argv):
        if argv[i] == "--include":
            includes.append(argv[i + 1])
            i += 2
        elif argv[i] == "--cells":
            cells = int(argv[i + 1])
            i += 2
        elif argv[i] == "--step":
            step = float(argv[i + 1])
            i += 2
        else:
            args.append(argv[i])
            i += 1
    if len(args) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    scene, name, out = args
    declared = {}
    for path in includes + [scene]:
        with open(path, encoding="latin-1") as f:
            Parser(tokenize(f.read()), declared).run()
    if name not in declared:
        raise SystemExit(f"{name}: not a solid declared in {scene}")
    node = declared[name]
    if isinstance(node, str):
        raise SystemExit(node)
    # Find the solid in a coarse grid, then sample its box finely (one cell of margin).
    # (A part thinner than the coarse grid could be missed there; the fine grid's sides are
    # checked below, so it cannot be cut off unnoticed.)
    coarse = 1.0
    field = sample(node, np.full(3, -40.0), np.full(3, 40.0), coarse)
    where = np.argwhere(field < 0)
    if len(where) == 0:
        raise SystemExit(f"{name}: the solid is empty inside [-40, 40]^3")
    lo = -40.0 + (where.min(axis=0) - 3) * coarse
    hi = -40.0 + (where.max(axis=0) + 3) * coarse
    step = step or (hi - lo).max() / cells
    field = sample(node, lo, hi, step)
    field[np.abs(field) < 1e-4 * step] = 1e-4 * step  # no grid vertex on the surface itself
    if (field[0, :, :] < 0).any() or (field[-1] < 0).any() or (field[:, 0] < 0).any() or (field[:, -1] < 0).any() \
            or (field[:, :, 0] < 0).any() or (field[:, :, -1] < 0).any():
        raise SystemExit(f"{name}: the solid reaches the sampled box's side (unbounded?)")
    vertices, faces = marching_tetrahedra(field, lo, step)
    with open(out, "w") as f:
        f.write(f"# {name} from {scene.split('/')[-1]}: CSG sampled at {step:.4f}, marching tetrahedra\n")
        for x, y, z in vertices:
            f.write(f"v {x:.5f} {y:.5f} {z:.5f}\n")
        for a, b, c in faces:
            f.write(f"f {a + 1} {b + 1} {c + 1}\n")
    print(f"{name}: {len(vertices)} vertices, {len(faces)} faces, grid step {step:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
