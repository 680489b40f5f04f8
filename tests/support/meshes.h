// Tiny hand-built meshes for tests, including the degenerate ones scans rarely give you.
#pragma once

#include <array>
#include <cmath>
#include <initializer_list>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle::test {

inline Mesh make(std::initializer_list<std::array<double, 3>> v, std::initializer_list<std::array<int, 3>> f) {
  Mesh m;
  m.positions.resize(static_cast<Eigen::Index>(v.size()), 3);
  Eigen::Index i = 0;
  for (const auto& p : v) {
    m.positions.row(i++) << p[0], p[1], p[2];
  }
  m.triangles.resize(static_cast<Eigen::Index>(f.size()), 3);
  i = 0;
  for (const auto& t : f) {
    m.triangles.row(i++) << t[0], t[1], t[2];
  }
  return m;
}

/// Unit square split into two consistently oriented triangles.
inline Mesh square() { return make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}}); }

/// Regular tetrahedron, outward oriented.
inline Mesh tetrahedron() {
  return make({{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}}, {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}});
}

/// Möbius strip of n quads (non-orientable, one boundary loop).
inline Mesh mobius(int n = 12) {
  Mesh m;
  m.positions.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * 3.14159265358979 * i / n, w = 0.3 * std::cos(a / 2), h = 0.3 * std::sin(a / 2);
    m.positions.row(2 * i) << (1 + w) * std::cos(a), (1 + w) * std::sin(a), h;
    m.positions.row(2 * i + 1) << (1 - w) * std::cos(a), (1 - w) * std::sin(a), -h;
  }
  m.triangles.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    int a = 2 * i, b = 2 * i + 1, c = 2 * ((i + 1) % n), d = c + 1;
    if (i == n - 1) std::swap(c, d);  // the half twist
    m.triangles.row(2 * i) << a, c, b;
    m.triangles.row(2 * i + 1) << b, c, d;
  }
  return m;
}

}  // namespace turnstyle::test
