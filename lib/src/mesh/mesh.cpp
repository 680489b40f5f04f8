#include "turnstyle/mesh/mesh.h"

#include <cmath>
#include <string>

namespace turnstyle {
namespace {

bool face_in_range(const Mesh& mesh, Eigen::Index f) {
  const Eigen::Index n = mesh.num_vertices();
  for (int k = 0; k < 3; ++k) {
    const auto v = mesh.triangles(f, k);
    if (v < 0 || v >= n) return false;
  }
  return true;
}

}  // namespace

BoundingBox bounding_box(const Mesh& mesh) {
  BoundingBox box;
  bool any = false;
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    const Eigen::Vector3d p = mesh.positions.row(i).transpose();
    if (!p.allFinite()) continue;
    if (!any) {
      box.min = box.max = p;
      any = true;
    } else {
      box.min = box.min.cwiseMin(p);
      box.max = box.max.cwiseMax(p);
    }
  }
  return box;
}

Eigen::VectorXd face_areas(const Mesh& mesh) {
  Eigen::VectorXd areas = Eigen::VectorXd::Zero(mesh.num_faces());
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    if (!face_in_range(mesh, f)) continue;
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, 0));
    const Eigen::Vector3d b = mesh.positions.row(mesh.triangles(f, 1));
    const Eigen::Vector3d c = mesh.positions.row(mesh.triangles(f, 2));
    areas(f) = 0.5 * (b - a).cross(c - a).norm();
  }
  return areas;
}

Eigen::Matrix<double, Eigen::Dynamic, 3> face_normals(const Mesh& mesh) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> normals =
      Eigen::Matrix<double, Eigen::Dynamic, 3>::Zero(mesh.num_faces(), 3);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    if (!face_in_range(mesh, f)) continue;
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, 0));
    const Eigen::Vector3d b = mesh.positions.row(mesh.triangles(f, 1));
    const Eigen::Vector3d c = mesh.positions.row(mesh.triangles(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (len > 0.0 && std::isfinite(len)) normals.row(f) = (n / len).transpose();
  }
  return normals;
}

double surface_area(const Mesh& mesh) { return face_areas(mesh).sum(); }

Status check_mesh(const Mesh& mesh, const Limits& limits) {
  if (mesh.num_vertices() == 0) return Status(ErrorCode::kDegenerateInput, "mesh has no vertices");
  if (mesh.num_faces() == 0) return Status(ErrorCode::kDegenerateInput, "mesh has no faces");
  TS_RETURN_IF_ERROR(check_limit("vertex count", static_cast<std::uint64_t>(mesh.num_vertices()),
                                 limits.max_vertices));
  TS_RETURN_IF_ERROR(
      check_limit("face count", static_cast<std::uint64_t>(mesh.num_faces()), limits.max_faces));
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    if (!mesh.positions.row(i).allFinite()) {
      return Status(ErrorCode::kDegenerateInput,
                    "vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    if (!face_in_range(mesh, f)) {
      return Status(ErrorCode::kInvalidArgument,
                    "face " + std::to_string(f) + " has a vertex index out of range [0, " +
                        std::to_string(mesh.num_vertices()) + ")");
    }
  }
  return Status();
}

Mesh concatenate(const Mesh& a, const Mesh& b) {
  Mesh out;
  out.positions.resize(a.num_vertices() + b.num_vertices(), 3);
  out.positions << a.positions, b.positions;
  out.triangles.resize(a.num_faces() + b.num_faces(), 3);
  out.triangles.topRows(a.num_faces()) = a.triangles;
  out.triangles.bottomRows(b.num_faces()) =
      b.triangles.array() + static_cast<std::int32_t>(a.num_vertices());
  return out;
}

}  // namespace turnstyle
