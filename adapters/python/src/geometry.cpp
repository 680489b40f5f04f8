// turnstyle's geometry in Python: mesh files, validation and repair, the cotangent operators,
// the Laplace–Beltrami eigenpairs, ADF / HKS, Reeb graphs and skeletons, outline curves and
// local descriptors, and the synthetic meshes the tests use.
#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "bindings.h"
#include "results_json.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/validate.h"
#include "turnstyle/pipeline/processor.h"
#include "turnstyle/reeb/reeb.h"
#include "turnstyle/reeb/skeleton.h"
#include "turnstyle/shape/descriptors.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/spectral/laplacian.h"
#include "turnstyle/spectral/spectral.h"
#include "turnstyle/synth/synthetic.h"

namespace turnstyle::python {
namespace {

/// A sparse matrix as SciPy's CSR triplet: ((data, indices, indptr), (rows, cols)), so that
/// scipy.sparse.csr_matrix(*triplet) is the matrix.
py::tuple csr_of(const SparseMatrix& matrix) {
  Eigen::SparseMatrix<double, Eigen::RowMajor, std::int32_t> csr = matrix;
  csr.makeCompressed();
  const auto nnz = static_cast<py::ssize_t>(csr.nonZeros());
  py::array_t<double> data(nnz);
  py::array_t<std::int32_t> indices(nnz), indptr(csr.rows() + 1);
  std::copy_n(csr.valuePtr(), nnz, data.mutable_data());
  std::copy_n(csr.innerIndexPtr(), nnz, indices.mutable_data());
  std::copy_n(csr.outerIndexPtr(), csr.rows() + 1, indptr.mutable_data());
  return py::make_tuple(py::make_tuple(data, indices, indptr), py::make_tuple(csr.rows(), csr.cols()));
}

MassKind mass_kind(const std::string& name) {
  if (name == "voronoi") return MassKind::kVoronoi;
  if (name == "barycentric") return MassKind::kBarycentric;
  raise_status(Status(ErrorCode::kInvalidArgument, "mass must be 'voronoi' or 'barycentric', not '" + name + "'"));
}

/// L and M of a mesh (what every spectral function starts from).
struct Operators {
  SparseMatrix L, M;
};
Result<Operators> operators_of(const Mesh& mesh, MassKind mass) {
  TS_ASSIGN_OR_RETURN(CotanLaplacian L, cotan_laplacian(mesh));
  TS_ASSIGN_OR_RETURN(SparseMatrix M, mass_matrix(mesh, mass));
  return Operators{std::move(L.L), std::move(M)};
}

/// The eigenbasis an ADF or HKS at times ≥ t needs (adf_eigenbasis: every eigenvalue whose
/// term reaches δ of the first one at t).
Eigenbasis diffusion_basis(const Mesh& mesh, double t) {
  return value_of(without_gil([&]() -> Result<Eigenbasis> {
    TS_ASSIGN_OR_RETURN(Operators ops, operators_of(mesh, MassKind::kVoronoi));
    return adf_eigenbasis(ops.L, ops.M, t);
  }));
}

/// The basis the features' spectral stage computes for `count` ShapeDNA values (processor.cpp):
/// count + 1 eigenpairs, at most #V − 1.
Result<Eigenbasis> spectral_stage_basis(const Mesh& mesh, int count) {
  EigenOptions options;
  options.k = std::min<int>(count + 1, static_cast<int>(mesh.num_vertices()) - 1);
  return mesh_eigenbasis(mesh, options);
}

py::array_t<double> column_array(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  std::copy_n(v.data(), v.size(), out.mutable_data());
  return out;
}

}  // namespace

namespace {

/// Mesh files and bytes in, (V, F) arrays out.
void bind_mesh_io(py::module_& m) {
  m.def(
      "read_mesh",
      [](const std::filesystem::path& path) {
        io::ImportedMesh imported = value_of(without_gil([&] { return io::read_mesh(path); }));
        return arrays_of(imported.mesh);
      },
      py::arg("path"),
      "Reads a mesh file (glTF/GLB with or without Draco, .drc, PLY, OBJ, STL, OFF) as (V, F): V float64 (n, 3), "
      "F int32 (m, 3). Raises turnstyle.Error for a missing, malformed or unsupported file.");
  m.def(
      "decode_mesh",
      [](py::bytes data) {
        const std::string bytes = data;
        io::ImportedMesh imported = value_of(without_gil([&] {
          return io::decode_mesh(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
        }));
        return arrays_of(imported.mesh);
      },
      py::arg("data"), "Decodes a mesh held in memory (the format told by its bytes: GLB, .drc, PLY, OBJ, STL, OFF) as (V, F).");
}

/// Validation, repair and the prepare stage.
void bind_mesh_checks(py::module_& m) {
  m.def(
      "validate",
      [](const VertexArray& V, const FaceArray& F) {
        const Mesh mesh = mesh_of(V, F);
        return to_python(json::mesh_report(without_gil([&] { return validate_mesh(mesh); })));
      },
      py::arg("V"), py::arg("F"),
      "The validation report of (V, F) as `turnstyle info --json` gives its \"report\": counts, bounds, area, components "
      "(genus, manifold, orientable) and problems (non-finite vertices, out-of-range, degenerate and duplicate faces, "
      "non-manifold edges and vertices, inconsistent orientation, isolated vertices).");
  m.def(
      "repair",
      [](const VertexArray& V, const FaceArray& F, double weld_tolerance, bool keep_largest_component) {
        const Mesh mesh = mesh_of(V, F);
        RepairOptions options;
        options.weld_tolerance = weld_tolerance;
        options.keep_largest_component = keep_largest_component;
        RepairedMesh repaired = value_of(without_gil([&] { return repair_mesh(mesh, options); }));
        py::tuple arrays = arrays_of(repaired.mesh);
        return py::make_tuple(arrays[0], arrays[1], to_python(json::repair_report(repaired)));
      },
      py::arg("V"), py::arg("F"), py::arg("weld_tolerance") = 0.0, py::arg("keep_largest_component") = false,
      "Repairs (V, F): welds vertices closer than weld_tolerance (0: exact copies; < 0: none), drops invalid, degenerate "
      "and duplicate faces, orients consistently. Returns (V, F, report) with report['actions'] saying what changed.");
  m.def(
      "prepare",
      [](const VertexArray& V, const FaceArray& F) {
        const Mesh mesh = mesh_of(V, F);
        std::vector<std::string> actions;
        Mesh prepared = value_of(without_gil([&] { return prepare_mesh(mesh, &actions); }));
        py::tuple arrays = arrays_of(prepared);
        return py::make_tuple(arrays[0], arrays[1], actions);
      },
      py::arg("V"), py::arg("F"),
      "The prepare stage every feature computation starts from (weld at 1e-9 of the diagonal, repair, scan debris "
      "dropped): (V, F, actions).");
}

/// The Laplace–Beltrami operators and their eigenpairs (§2.1.3).
void bind_operators(py::module_& m) {
  m.def(
      "cotan_laplacian",
      [](const VertexArray& V, const FaceArray& F) {
        const Mesh mesh = mesh_of(V, F);
        CotanLaplacian L = value_of(without_gil([&] { return cotan_laplacian(mesh); }));
        return csr_of(L.L);
      },
      py::arg("V"), py::arg("F"),
      "The cotangent stiffness matrix L (thesis §2.1.3; symmetric positive semi-definite, rows summing to 0, fᵀLf = ∫|∇f|²) "
      "as a SciPy CSR triplet ((data, indices, indptr), shape): scipy.sparse.csr_matrix(*turnstyle.cotan_laplacian(V, F)).");
  m.def(
      "mass_matrix",
      [](const VertexArray& V, const FaceArray& F, const std::string& mass) {
        const Mesh mesh = mesh_of(V, F);
        const MassKind kind = mass_kind(mass);
        return csr_of(value_of(without_gil([&] { return mass_matrix(mesh, kind); })));
      },
      py::arg("V"), py::arg("F"), py::arg("mass") = "voronoi",
      "The lumped mass matrix M ('voronoi': mixed Voronoi areas; 'barycentric': a third of each triangle) as a SciPy CSR "
      "triplet; its trace is the surface area.");
  m.def(
      "laplace_eigenpairs",
      [](const VertexArray& V, const FaceArray& F, int k, py::object dtype, const std::string& mass, std::optional<double> sigma,
         double tolerance, unsigned threads) {
        const Mesh mesh = mesh_of(V, F);
        const py::dtype wanted = py::dtype::from_args(dtype);
        const bool single = wanted.is(py::dtype::of<float>()) || wanted.equal(py::dtype::of<float>());
        if (!single && !wanted.equal(py::dtype::of<double>())) {
          raise_status(Status(ErrorCode::kInvalidArgument, "dtype must be float32 or float64"));
        }
        EigenOptions options;
        options.k = k;
        options.tolerance = tolerance;
        options.threads = threads;
        options.float_vectors = single;
        if (sigma) options.sigma = *sigma;
        const MassKind kind = mass_kind(mass);
        Eigenbasis basis = value_of(without_gil([&] { return mesh_eigenbasis(mesh, options, kind); }));
        py::array_t<double> values = column_array(basis.values);
        // The eigenvectors are moved into the array (pybind11 keeps the Eigen matrix alive in a
        // capsule): no copy, Fortran order (#V, k).
        py::object vectors = single ? py::cast(std::move(basis.vectors_f32)) : py::cast(std::move(basis.vectors));
        return py::make_tuple(values, vectors);
      },
      py::arg("V"), py::arg("F"), py::arg("k"), py::arg("dtype") = py::dtype::of<double>(), py::arg("mass") = "voronoi",
      py::arg("sigma") = py::none(), py::arg("tolerance") = 1e-10, py::arg("threads") = 0,
      "The k smallest eigenpairs of L φ = λ M φ (shift-invert Lanczos, thesis §2.1.3, §3.4): (values (k,), vectors (#V, k)) "
      "with M-orthonormal vectors, float64 or float32 (dtype=numpy.float32 halves the answer; computed in double). The "
      "vectors are the library's own buffer, not a copy. The GIL is released while solving.");
}

/// Diffusion, Reeb graphs and skeletons (chapters 5 and 6).
void bind_diffusion(py::module_& m) {
  m.def(
      "auto_diffusion",
      [](const VertexArray& V, const FaceArray& F, double t, bool normalized) {
        const Mesh mesh = mesh_of(V, F);
        const Eigenbasis basis = diffusion_basis(mesh, t);
        return column_array(value_of(normalized ? normalized_auto_diffusion(basis, t) : auto_diffusion(basis, t)));
      },
      py::arg("V"), py::arg("F"), py::arg("t") = 0.5, py::arg("normalized") = false,
      "The Auto Diffusion Function at time t (thesis §5.2, t relative to 1/λ₁), one value per vertex; normalized=True "
      "scales it to [0, 1] (chapter 6).");
  m.def(
      "heat_kernel_signature",
      [](const VertexArray& V, const FaceArray& F, std::vector<double> times) {
        if (times.empty()) raise_status(Status(ErrorCode::kInvalidArgument, "heat_kernel_signature needs at least one time"));
        for (double t : times) {
          if (!(t > 0) || !std::isfinite(t)) raise_status(Status(ErrorCode::kInvalidArgument, "times must be finite and > 0"));
        }
        const Mesh mesh = mesh_of(V, F);
        const Eigenbasis basis = diffusion_basis(mesh, *std::min_element(times.begin(), times.end()));
        return py::cast(heat_kernel_signature(basis, times));
      },
      py::arg("V"), py::arg("F"), py::arg("times"),
      "The heat kernel signature k_t(x, x) at each time (absolute times; thesis §3.4.2), (#V, len(times)), from the "
      "eigenpairs the smallest time needs.");
  m.def(
      "reeb_graph",
      [](const VertexArray& V, const FaceArray& F, const Eigen::VectorXd& f) {
        const Mesh mesh = mesh_of(V, F);
        if (f.size() != mesh.num_vertices()) raise_status(Status(ErrorCode::kInvalidArgument, "f needs one value per vertex"));
        return to_python(value_of(without_gil([&]() -> Result<nlohmann::json> {
          TS_ASSIGN_OR_RETURN(ReebGraph g, reeb_graph(mesh, f));
          return json::reeb(g, reeb_skeleton(mesh, f, g));
        })));
      },
      py::arg("V"), py::arg("F"), py::arg("f"),
      "The Reeb graph of the function f (one value per vertex; thesis §5.3) as `turnstyle analyze --reeb --json` gives "
      "it: nodes (vertex, type, value), edges (start, end, vertices), loops, components, critical counts and the Reeb "
      "skeleton's polylines.");
  m.def(
      "skeleton",
      [](const VertexArray& V, const FaceArray& F, double t, double kappa, int refinements) {
        if (refinements < 0 || refinements > 4) raise_status(Status(ErrorCode::kInvalidArgument, "refinements takes 0 … 4"));
        const Mesh mesh = mesh_of(V, F);
        const Eigenbasis basis = diffusion_basis(mesh, t / std::pow(2.0, refinements));
        SkeletonOptions options;
        options.t = t;
        options.kappa = kappa;
        options.refinements = refinements;
        Skeleton s = value_of(without_gil([&] { return adf_skeleton(mesh, basis, options); }));
        py::dict out = to_python(json::skeleton(s));
        out["vertex_segment"] = py::cast(Eigen::Map<const Eigen::VectorXi>(s.vertex_segment.data(), static_cast<Eigen::Index>(s.vertex_segment.size())).eval());
        return out;
      },
      py::arg("V"), py::arg("F"), py::arg("t") = 0.5, py::arg("kappa") = 0.05, py::arg("refinements") = 2,
      "The ADF skeleton (thesis §5.5): joints, bones (with their points), segments and, per vertex, its segment "
      "('vertex_segment', int32 array).");
}

/// The shape features: outline, local descriptors, ShapeDNA, the ADF signature.
void bind_shape_features(py::module_& m) {
  m.def(
      "outline",
      [](const VertexArray& V, const FaceArray& F, int samples) {
        const Mesh mesh = mesh_of(V, F);
        OutlineOptions options;
        options.samples = samples;
        Outline o = value_of(without_gil([&] { return outline(mesh, options); }));
        py::dict out = to_python(json::outline(o));
        out["curve"] = py::cast(Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>(o.curve));
        return out;
      },
      py::arg("V"), py::arg("F"), py::arg("samples") = 256,
      "The symmetry axis and outline curve (thesis §7.5.1) as `turnstyle analyze --outline --json` gives them, with "
      "'curve' a float64 (samples, 2) array of (radius, height), unit height.");
  m.def(
      "descriptors",
      [](const VertexArray& V, const FaceArray& F, int base_points, int bins, std::uint64_t seed, unsigned threads) {
        const Mesh mesh = mesh_of(V, F);
        DescriptorOptions options;
        options.base_points = base_points;
        options.bins = bins;
        options.seed = seed;
        options.threads = threads;
        DescriptorSet d = value_of(without_gil([&] { return compute_descriptors(mesh, options); }));
        std::vector<std::string> names;
        for (int i = 0; i < kDescriptorCount; ++i) names.push_back(descriptor_name(i));
        py::dict out;
        out["names"] = names;
        out["bins"] = d.bins;
        out["first"] = py::cast(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(d.first));
        out["second"] = py::cast(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(d.second));
        return out;
      },
      py::arg("V"), py::arg("F"), py::arg("base_points") = 1000, py::arg("bins") = 32, py::arg("seed") = 11, py::arg("threads") = 0,
      "The 56 local descriptors and D2 (thesis §7.4.2) as soft histograms of two samplings: 'names' (57), 'first' and "
      "'second' (57, bins) arrays.");
  m.def(
      "shape_dna",
      [](const VertexArray& V, const FaceArray& F, int count) {
        const Mesh mesh = mesh_of(V, F);
        return column_array(value_of(without_gil([&]() -> Result<Eigen::VectorXd> {
          TS_ASSIGN_OR_RETURN(Eigenbasis basis, spectral_stage_basis(mesh, count));
          return turnstyle::shape_dna(basis, surface_area(mesh), count);
        })));
      },
      py::arg("V"), py::arg("F"), py::arg("count") = 30,
      "ShapeDNA (thesis §3.4.3): the first `count` non-zero eigenvalues scaled by the surface area (isometry-invariant).");
  m.def(
      "adf_signature",
      [](const VertexArray& V, const FaceArray& F, int count) {
        const Mesh mesh = mesh_of(V, F);
        return column_array(value_of(without_gil([&]() -> Result<Eigen::VectorXd> {
          TS_ASSIGN_OR_RETURN(Eigenbasis basis, spectral_stage_basis(mesh, count));
          TS_ASSIGN_OR_RETURN(SparseMatrix mass, mass_matrix(mesh));
          return turnstyle::adf_signature(basis, mass.diagonal());
        })));
      },
      py::arg("V"), py::arg("F"), py::arg("count") = 30,
      "The ADF signature (60 values: area quantiles of the ADF over its mean at six times, log; isometry- and "
      "scale-invariant) from the basis of `count` non-zero eigenpairs the features' spectral stage uses.");
}

/// turnstyle.synthetic: meshes with known answers.
void bind_synthetic(py::module_& m) {
  py::module_ synth = m.def_submodule("synthetic", "Meshes with known answers, for tests and examples.");
  synth.def(
      "icosphere", [](int level, double radius) { return arrays_of(synth::icosphere(level, radius)); }, py::arg("level") = 4,
      py::arg("radius") = 1.0, "A subdivided icosahedron on the sphere of `radius` (level 4: 2562 vertices).");
  synth.def(
      "torus", [](double R, double r, int nu, int nv) { return arrays_of(synth::uv_torus(R, r, nu, nv)); }, py::arg("major_radius") = 1.0,
      py::arg("minor_radius") = 0.35, py::arg("nu") = 64, py::arg("nv") = 24, "A torus as a (nu × nv) grid.");
  synth.def(
      "bumpy_sphere", [](std::int64_t vertices, std::uint64_t seed) { return arrays_of(synth::bumpy_sphere(vertices, seed)); },
      py::arg("vertices"), py::arg("seed") = 1, "A sphere with smooth bumps of about `vertices` vertices (the benchmarks' mesh).");
}

}  // namespace

void bind_geometry(py::module_& m) {
  bind_mesh_io(m);
  bind_mesh_checks(m);
  bind_operators(m);
  bind_diffusion(m);
  bind_shape_features(m);
  bind_synthetic(m);
}

}  // namespace turnstyle::python
