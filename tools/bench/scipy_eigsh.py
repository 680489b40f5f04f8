#!/usr/bin/python3
"""SciPy side of the eigensolver benchmark: eigsh(L, k, M, sigma) — ARPACK with SuperLU,
the thesis's own stack — on the Matrix Market files bench_eigs wrote. Writes DIR/scipy.txt.
With "symmetric", the shift-invert operator is SuperLU in symmetric mode (minimum degree on
A + Aᵀ, diagonal pivots, BENCHMARKING.md: a further 1.2–1.8× for SciPy) passed as OPinv.
Usage: scipy_eigsh.py DIR K [SIGMA [symmetric]]"""
import sys, time

if any(a in ("-h", "--help") for a in sys.argv[1:]):
    sys.exit(print(__doc__))
if len(sys.argv) < 3:
    sys.exit(__doc__)
import numpy as np
import scipy.io, scipy.sparse.linalg as sla

d, k = sys.argv[1], int(sys.argv[2])
sigma = float(sys.argv[3]) if len(sys.argv) > 3 else -1.0
L = scipy.io.mmread(f"{d}/L.mtx").tocsc()
M = scipy.io.mmread(f"{d}/M.mtx").tocsc()
symmetric = len(sys.argv) > 4 and sys.argv[4] == "symmetric"
t0 = time.perf_counter()
if symmetric:
    lu = sla.splu((L - sigma * M).tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    opinv = sla.LinearOperator(L.shape, matvec=lu.solve, dtype=L.dtype)
    vals, vecs = sla.eigsh(L, k=k, M=M, sigma=sigma, which="LM", tol=1e-10, OPinv=opinv)
else:
    vals, vecs = sla.eigsh(L, k=k, M=M, sigma=sigma, which="LM", tol=1e-10)
t = time.perf_counter() - t0
order = np.argsort(vals)
vals, vecs = vals[order], vecs[:, order]
res = max(np.linalg.norm(L @ vecs[:, i] - vals[i] * (M @ vecs[:, i])) / max(1.0, abs(vals[i])) for i in range(k))
np.savetxt(f"{d}/scipy.txt", vals, fmt="%.17g")
try:
    from threadpoolctl import threadpool_info
    blas = "; ".join(f"{p.get('internal_api')} {p.get('version') or ''} {p.get('architecture') or ''} {p.get('num_threads')} threads"
                     for p in threadpool_info()) or "reference BLAS"
except ImportError:
    blas = "unknown (no threadpoolctl)"
print(f"scipy{' (symmetric SuperLU)' if symmetric else ''}: k={k} in {t:.3f} s wall, max residual {res:.2e} (BLAS: {blas})")
