#!/usr/bin/env python3
"""Diagnostic (issue 18): how far the 3D descriptors of a real piece move when only its
triangulation changes. Every triangle of every piece in DATA_DIR/manifest.csv is split in four
at its edge midpoints (the same surface, four times the triangles); per metric, the mean L1
distance between a piece's and its copy's histograms is divided by the mean distance between
two different pieces. 0 would be a descriptor blind to the triangulation.

Usage: PYTHONPATH=build/adapters/python remesh_drift.py DATA_DIR
(the turnstyle Python module and NumPy; docs/results.md, "Small patches on coarse CAD meshes")
"""
import csv
import os
import sys

import numpy as np
import turnstyle


def split_in_four(V, F):
    """Midpoint subdivision: each triangle into four, shared edges split once."""
    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = len(V) + inverse.reshape(3, -1).T  # the midpoints of edges (0 1), (1 2), (2 0)
    V2 = np.vstack([V, 0.5 * (V[unique[:, 0]] + V[unique[:, 1]])])
    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    F2 = np.vstack([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return V2, F2


def histograms(V, F):
    V, F, _ = turnstyle.prepare(V, F.astype(np.int64))
    d = turnstyle.descriptors(V, F.astype(np.int64))
    return 0.5 * (d["first"] + d["second"]), d["names"]


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    with open(os.path.join(argv[1], "manifest.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    original, copy = [], []
    for r in rows:
        V, F = turnstyle.read_mesh(os.path.join(argv[1], r["path"]))
        h, names = histograms(V, F.astype(np.int64))
        original.append(h)
        copy.append(histograms(*split_in_four(V, F.astype(np.int64)))[0])
    original, copy = np.array(original), np.array(copy)
    n = len(rows)
    same = np.abs(original - copy).sum(axis=2).mean(axis=0)
    other = np.mean([np.abs(original[i] - original[j]).sum(axis=1) for i in range(n) for j in range(n) if i != j], axis=0)
    ratio = same / other
    print(f"{n} pieces, each against its copy split in four: drift / distance to other pieces, mean of 57 metrics {ratio.mean():.3f}")
    smallest = [k for k, name in enumerate(names) if name.endswith("@0.01")]
    print(f"  the smallest radius (@0.01) alone: {ratio[smallest].mean():.3f}")
    for k in np.argsort(-ratio)[:6]:
        print(f"  {names[k]:<28} {ratio[k]:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
