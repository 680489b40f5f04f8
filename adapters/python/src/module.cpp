// turnstyle._turnstyle: the extension behind the Python package `turnstyle` (issue 22).
#include <limits>
#include <string>

#include "bindings.h"
#include "turnstyle/base/version.h"

namespace turnstyle::python {

void raise_status(const Status& status) {
  py::object type = py::module_::import("turnstyle._turnstyle").attr("Error");
  py::object error = type(status.to_string());
  error.attr("code") = error_code_name(status.code());
  error.attr("message") = status.message();
  PyErr_SetObject(type.ptr(), error.ptr());
  throw py::error_already_set();
}

Mesh mesh_of(const VertexArray& vertices, const FaceArray& faces) {
  if (vertices.ndim() != 2 || vertices.shape(1) != 3) {
    raise_status(Status(ErrorCode::kInvalidArgument, "vertices must have shape (n, 3)"));
  }
  if (faces.ndim() != 2 || faces.shape(1) != 3) raise_status(Status(ErrorCode::kInvalidArgument, "faces must have shape (m, 3)"));
  Mesh mesh;
  mesh.positions.resize(vertices.shape(0), 3);
  mesh.triangles.resize(faces.shape(0), 3);
  auto v = vertices.unchecked<2>();
  for (py::ssize_t i = 0; i < vertices.shape(0); ++i) {
    for (py::ssize_t c = 0; c < 3; ++c) mesh.positions(i, c) = v(i, c);
  }
  auto f = faces.unchecked<2>();
  for (py::ssize_t i = 0; i < faces.shape(0); ++i) {
    for (py::ssize_t c = 0; c < 3; ++c) {
      const std::int64_t index = f(i, c);
      if (index < std::numeric_limits<std::int32_t>::min() || index > std::numeric_limits<std::int32_t>::max()) {
        raise_status(Status(ErrorCode::kInvalidArgument, "face " + std::to_string(i) + ": index " + std::to_string(index) + " is outside int32"));
      }
      mesh.triangles(i, c) = static_cast<std::int32_t>(index);
    }
  }
  return mesh;
}

py::tuple arrays_of(const Mesh& mesh) {
  py::array_t<double> v({mesh.num_vertices(), Eigen::Index{3}});
  py::array_t<std::int32_t> f({mesh.num_faces(), Eigen::Index{3}});
  auto vv = v.mutable_unchecked<2>();
  auto ff = f.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) vv(i, c) = mesh.positions(i, c);
  }
  for (Eigen::Index i = 0; i < mesh.num_faces(); ++i) {
    for (int c = 0; c < 3; ++c) ff(i, c) = mesh.triangles(i, c);
  }
  return py::make_tuple(std::move(v), std::move(f));
}

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

}  // namespace turnstyle::python

PYBIND11_MODULE(_turnstyle, m) {
  namespace py = pybind11;
  m.doc() = "turnstyle: shape analysis of scanned meshes (Laplace–Beltrami spectrum, ADF, Reeb graphs, outline curves, "
            "local descriptors, style/function labels and replacement candidates).";
  // turnstyle.Error: every failure of the library, with .code (e.g. "invalid_argument",
  // "corrupted", "not_found") and .message.
  py::object error = py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc("turnstyle.Error",
                                               "A failure reported by the turnstyle library: .code is its error code name "
                                               "(invalid_argument, not_found, io_error, corrupted, unsupported, ...), .message its text.",
                                               PyExc_RuntimeError, nullptr));
  m.add_object("Error", error);
  m.attr("__version__") = turnstyle::version_string();
  turnstyle::python::bind_geometry(m);
  turnstyle::python::bind_shapes(m);
}
