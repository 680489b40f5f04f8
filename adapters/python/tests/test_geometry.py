"""Geometry from Python against analytic truth (the sphere's spectrum, a torus's Reeb graph),
files written by third-party tools, and the CLI's JSON for the same file."""
import csv
import math
import threading

import numpy as np
import pytest

import turnstyle
from conftest import FIXTURES, run_cli


def dense(csr):
    (data, indices, indptr), shape = csr
    out = np.zeros(shape)
    for row in range(shape[0]):
        out[row, indices[indptr[row]:indptr[row + 1]]] = data[indptr[row]:indptr[row + 1]]
    return out


def test_read_mesh_matches_the_counts_third_party_tools_wrote():
    with open(FIXTURES / "expected.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 4
    for row in rows:
        V, F = turnstyle.read_mesh(FIXTURES / row["file"])
        assert V.dtype == np.float64 and F.dtype == np.int32
        assert V.shape == (int(row["vertices"]), 3) and F.shape == (int(row["triangles"]), 3)
        assert V.min(axis=0) == pytest.approx([float(row[k]) for k in ("min_x", "min_y", "min_z")], rel=1e-6)
        assert F.min() >= 0 and F.max() < len(V)


def test_decode_mesh_of_bytes_equals_read_mesh():
    path = FIXTURES / "bunny_draco_edgebreaker.glb"
    V, F = turnstyle.read_mesh(path)
    V2, F2 = turnstyle.decode_mesh(path.read_bytes())
    assert np.array_equal(V, V2) and np.array_equal(F, F2)


def test_validate_is_the_report_of_info_json():
    path = FIXTURES / "bunny_plain.glb"
    V, F = turnstyle.read_mesh(path)
    assert turnstyle.validate(V, F) == run_cli("info", path, "--json")["report"]


def test_validate_reports_bad_input_and_bad_shapes_raise():
    V, F = turnstyle.synthetic.icosphere(1)
    V = V.copy()
    V[3, 1] = np.nan
    report = turnstyle.validate(V, F)
    assert report["problems"]["nonfinite_vertices"]["count"] == 1
    assert report["clean"] is False
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.validate(V[:, :2], F)
    assert e.value.code == "invalid_argument"
    with pytest.raises(turnstyle.Error):
        turnstyle.validate(V, np.array([[0, 1, 2**40]]))
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.cotan_laplacian(V, F)  # a NaN position is refused, not propagated
    assert e.value.code in ("degenerate_input", "invalid_argument")


def test_repair_welds_and_reports():
    V, F = turnstyle.synthetic.icosphere(2)
    # Every face its own three vertices (a triangle soup, as an STL file is).
    soup_v = V[F.reshape(-1)]
    soup_f = np.arange(len(soup_v), dtype=np.int64).reshape(-1, 3)
    V2, F2, report = turnstyle.repair(soup_v, soup_f, weld_tolerance=1e-9)
    assert V2.shape == V.shape and F2.shape == F.shape
    assert any("weld" in a for a in report["actions"])


def test_sphere_spectrum_is_l_times_l_plus_1_with_multiplicity_2l_plus_1():
    V, F = turnstyle.synthetic.icosphere(4)
    values, vectors = turnstyle.laplace_eigenpairs(V, F, 16)
    assert values.shape == (16,) and vectors.shape == (len(V), 16)
    assert abs(values[0]) < 1e-8
    expected = [l * (l + 1) for l in range(1, 4) for _ in range(2 * l + 1)]
    assert values[1:16] == pytest.approx(expected, rel=0.01)


def test_eigenvectors_are_the_librarys_buffer_m_orthonormal_and_float32_on_request():
    V, F = turnstyle.synthetic.icosphere(2)
    values, vectors = turnstyle.laplace_eigenpairs(V, F, 8)
    assert not vectors.flags["OWNDATA"] and vectors.base is not None  # moved, not copied
    assert vectors.flags["F_CONTIGUOUS"]
    M = dense(turnstyle.mass_matrix(V, F))
    assert vectors.T @ M @ vectors == pytest.approx(np.eye(8), abs=1e-8)
    L = dense(turnstyle.cotan_laplacian(V, F))
    assert L @ vectors == pytest.approx(M @ vectors * values, abs=1e-7)
    values32, vectors32 = turnstyle.laplace_eigenpairs(V, F, 8, dtype=np.float32)
    assert vectors32.dtype == np.float32 and not vectors32.flags["OWNDATA"]
    assert values32 == pytest.approx(values, rel=1e-9)
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.laplace_eigenpairs(V, F, 8, dtype=np.int32)
    assert e.value.code == "invalid_argument"
    with pytest.raises(turnstyle.Error):
        turnstyle.laplace_eigenpairs(V, F, len(V) + 5)


def test_operators_are_scipy_csr_triplets_with_the_laplacians_properties():
    V, F = turnstyle.synthetic.icosphere(2)
    (data, indices, indptr), shape = turnstyle.cotan_laplacian(V, F)
    assert shape == (len(V), len(V)) and indptr.shape == (len(V) + 1,) and indptr[-1] == len(data) == len(indices)
    L = dense(((data, indices, indptr), shape))
    assert L == pytest.approx(L.T, abs=1e-12)
    assert L.sum(axis=1) == pytest.approx(np.zeros(len(V)), abs=1e-9)
    M = dense(turnstyle.mass_matrix(V, F))
    area = np.trace(M)
    corners = V[F]
    triangles = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    assert area == pytest.approx(triangles.sum(), rel=1e-12)  # the Voronoi cells tile the surface
    # The coordinates are eigenfunctions of the sphere with λ = 2: L x ≈ 2 M x.
    assert L @ V[:, 0] == pytest.approx(2 * M @ V[:, 0], abs=0.01)
    bary = dense(turnstyle.mass_matrix(V, F, mass="barycentric"))
    assert np.trace(bary) == pytest.approx(area, rel=1e-12)
    with pytest.raises(turnstyle.Error):
        turnstyle.mass_matrix(V, F, mass="lumped")


def test_adf_and_hks_on_a_sphere_are_constant():
    V, F = turnstyle.synthetic.icosphere(3)
    adf = turnstyle.auto_diffusion(V, F, 0.5)
    assert adf.shape == (len(V),)
    assert adf.std() < 0.02 * adf.mean()
    V, F = turnstyle.synthetic.icosphere(4)
    hks = turnstyle.heat_kernel_signature(V, F, [0.1, 1.0])
    assert hks.shape == (len(V), 2)
    # The unit sphere's heat kernel on the diagonal: Σ_l (2l + 1) e^{−l(l+1)t} / 4π (level 4:
    # 0.7 % above it at t = 0.1, 3.1 % at level 3 — the O(h²) of the discretization).
    for column, t in enumerate((0.1, 1.0)):
        exact = sum((2 * l + 1) * math.exp(-l * (l + 1) * t) for l in range(40)) / (4 * math.pi)
        assert hks[:, column].mean() == pytest.approx(exact, rel=0.015)
        assert hks[:, column].std() < 0.02 * exact
    with pytest.raises(turnstyle.Error):
        turnstyle.heat_kernel_signature(V, F, [])


def test_reeb_graph_of_a_torus_height_has_one_loop():
    V, F = turnstyle.synthetic.torus()
    height = V[:, 0] + 1e-3 * V[:, 1]  # across the hole: min, two saddles, max
    g = turnstyle.reeb_graph(V, F, height)
    assert g["loops"] == 1
    assert g["critical"]["sources"] == 1 and g["critical"]["sinks"] == 1 and g["critical"]["saddles"] == 2
    with pytest.raises(turnstyle.Error):
        turnstyle.reeb_graph(V, F, height[:-1])


def test_outline_and_skeleton_are_the_clis(chess):
    path = chess / "set01_queen.glb"
    V, F = turnstyle.read_mesh(path)
    diag = np.linalg.norm(V.max(axis=0) - V.min(axis=0))
    V, F, _ = turnstyle.repair(V, F, weld_tolerance=1e-9 * diag)  # as the CLI's analyze prepares a mesh
    mine = turnstyle.outline(V, F, samples=64)
    theirs = run_cli("analyze", path, "--outline", "--samples", 64, "--json")["outline"]
    assert mine["curve"].shape == (64, 2)
    assert mine["curve"].tolist() == theirs["curve"]
    assert mine["axis"] == theirs["axis"] and mine["height"] == theirs["height"]
    sk = turnstyle.skeleton(V, F, t=0.5, refinements=1)
    cli = run_cli("analyze", path, "--reeb", "--t", 0.5, "--refine", 1, "--json")["reeb"]["skeleton"]
    assert sk["segments"] == cli["segments"] and sk["segment_sizes"] == cli["segment_sizes"]
    assert sk["vertex_segment"].shape == (len(V),)
    assert np.bincount(sk["vertex_segment"]).tolist() == cli["segment_sizes"]


def test_descriptors_and_shape_dna():
    V, F = turnstyle.synthetic.icosphere(3)
    d = turnstyle.descriptors(V, F, base_points=200, bins=16)
    assert len(d["names"]) == 57 and d["first"].shape == (57, 16) and d["second"].shape == (57, 16)
    dna = turnstyle.shape_dna(V, F, count=8)
    # A sphere's: λ·area/(4π) = l(l+1) once scaled by the area (ShapeDNA is scale-invariant).
    V2 = 3.0 * V
    assert turnstyle.shape_dna(V2, F, count=8) == pytest.approx(dna, rel=1e-6)
    # The ADF signature of a sphere from complete eigenspaces (degrees 1 to 4: 24 non-zero
    # pairs) is ~0: its ADF is constant; scaled, it is the same; an ellipsoid's is not.
    adf = turnstyle.adf_signature(V, F, count=24)
    assert adf.shape == (60,) and np.abs(adf).max() < 0.02
    assert turnstyle.adf_signature(V2, F, count=24) == pytest.approx(adf, abs=1e-6)
    E = V * np.array([1.0, 1.0, 2.0])
    assert np.abs(turnstyle.adf_signature(E, F, count=24) - adf).mean() > 0.05
    with pytest.raises(turnstyle.Error):  # count 0: the basis holds the zero mode alone
        turnstyle.adf_signature(V, F, count=0)


def test_long_calls_release_the_gil():
    V, F = turnstyle.synthetic.icosphere(5)
    done = threading.Event()
    worker = threading.Thread(target=lambda: (turnstyle.laplace_eigenpairs(V, F, 40), done.set()))
    ticks = 0
    worker.start()
    while not done.is_set():
        ticks += 1
    worker.join()
    # With the GIL held through the solve this loop would not run while it lasts.
    assert ticks > 10000


def test_the_stub_declares_every_public_name():
    import ast
    import pathlib
    stub = pathlib.Path(turnstyle.__file__).with_name("__init__.pyi")
    tree = ast.parse(stub.read_text())
    declared = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    declared |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    assert set(turnstyle.__all__) <= declared
    for name in turnstyle.__all__:
        if name != "__version__":
            assert getattr(turnstyle, name).__doc__, name
