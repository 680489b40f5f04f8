#!/usr/bin/env python3
"""The Python module's call overhead (issue 22): turnstyle.laplace_eigenpairs against the same
C++ call (mesh_eigenbasis, via `bench_eigs mesh`) on the same mesh, in one run, interleaved.

    PYTHONPATH=build/adapters/python /usr/bin/python3 tools/bench/python_overhead.py build/tools/bench/bench_eigs \
        [--sizes 1000:20:15,100000:50:3] [--threads 0]

Each size is VERTICES:K:REPEATS. Prints the median wall seconds of each side, the ratio
(Python / C++) and the overhead in per cent; checks that both found the same λ_k and that the
eigenvectors came back without a copy.
"""
import argparse
import statistics
import subprocess
import time

import numpy as np

import turnstyle


def cpp_times(bench, vertices, k, repeats, threads):
    out = subprocess.run([bench, "mesh", "--vertices", str(vertices), "--k", str(k), "--repeat", str(repeats),
                          "--threads", str(threads)], capture_output=True, text=True, check=True).stdout
    rows = [line.split() for line in out.splitlines() if line.startswith("c++")]
    return [float(r[4]) for r in rows], float(rows[-1][-1].rstrip(")"))


def python_times(V, F, k, repeats, threads):
    times, lam = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        values, vectors = turnstyle.laplace_eigenpairs(V, F, k, threads=threads)
        times.append(time.perf_counter() - t0)
        lam = values[k - 1]
        assert not vectors.flags["OWNDATA"], "the eigenvectors were copied"
    return times, lam


def main():
    p = argparse.ArgumentParser()
    p.add_argument("bench_eigs")
    p.add_argument("--sizes", default="1000:20:15,100000:50:3")
    p.add_argument("--threads", type=int, default=0)
    a = p.parse_args()
    print(f"{'vertices':>9} {'k':>4} {'reps':>4} {'C++ s':>10} {'Python s':>10} {'ratio':>7} {'overhead':>9}")
    for spec in a.sizes.split(","):
        vertices, k, repeats = (int(x) for x in spec.split(":"))
        V, F = turnstyle.synthetic.bumpy_sphere(vertices, 1)
        # Interleaved halves, so that a slow minute of the machine falls on both sides.
        first = (repeats + 1) // 2
        c1, lam_c = cpp_times(a.bench_eigs, vertices, k, first, a.threads)
        p1, lam_p = python_times(V, F, k, first, a.threads)
        c2, _ = cpp_times(a.bench_eigs, vertices, k, repeats - first, a.threads) if repeats > first else ([], None)
        p2, _ = python_times(V, F, k, repeats - first, a.threads) if repeats > first else ([], None)
        c, py = statistics.median(c1 + c2), statistics.median(p1 + p2)
        assert abs(lam_c - lam_p) <= 1e-9 * abs(lam_c), (lam_c, lam_p)
        print(f"{len(V):>9} {k:>4} {repeats:>4} {c:>10.4f} {py:>10.4f} {py / c:>7.3f} {100 * (py / c - 1):>8.1f}%")


if __name__ == "__main__":
    main()
