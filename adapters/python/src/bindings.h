// Shared pieces of the Python module `turnstyle` (pybind11): errors as turnstyle.Error with
// the library's code and message, meshes from and to NumPy arrays, JSON documents as the
// dictionaries `json.loads` gives for the CLI's output.
#pragma once
#include <cstdint>
#include <utility>

#include <nlohmann/json.hpp>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "turnstyle/base/status.h"
#include "turnstyle/mesh/mesh.h"

namespace turnstyle::python {

namespace py = pybind11;

/// Vertex positions as the module takes them: any array convertible to float64, shape (n, 3).
using VertexArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
/// Faces as the module takes them: any integer array, shape (m, 3), 0-based.
using FaceArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

/// Raises turnstyle.Error(message) with `.code` (error_code_name, e.g. "invalid_argument") and
/// `.message`. Needs the GIL.
[[noreturn]] void raise_status(const Status& status);

inline void check(const Status& status) {
  if (!status.ok()) raise_status(status);
}

/// The value of `result`, or turnstyle.Error.
template <class T>
T value_of(Result<T>&& result) {
  if (!result.ok()) raise_status(result.status());
  return std::move(result).value();
}

/// Runs `f` without the GIL (the library's work takes no Python object) and returns its result.
template <class F>
auto without_gil(F&& f) {
  py::gil_scoped_release release;
  return f();
}

/// A Mesh copied from (V, F); turnstyle.Error(invalid_argument) for a wrong shape or an index
/// outside int32. Positions and indices are not validated further (validate() does that).
Mesh mesh_of(const VertexArray& vertices, const FaceArray& faces);

/// (V float64 (n, 3), F int32 (m, 3)), C order.
py::tuple arrays_of(const Mesh& mesh);

/// The dictionary (list, number, …) that json.loads gives for `j.dump()`: what a script
/// reading the CLI's --json output gets (NaN as None, as the CLI prints null).
py::object to_python(const nlohmann::json& j);


void bind_geometry(py::module_& m);
void bind_shapes(py::module_& m);

}  // namespace turnstyle::python
