// Surfaces with known slippable motions, as meshes, for the local-descriptor tests.
#pragma once

#include <cmath>
#include <functional>

#include "turnstyle/mesh/mesh.h"

namespace turnstyle::test {

/// Grid mesh of the parametric surface f(u, v), u ∈ [u0, u1], v ∈ [v0, v1], n × n quads.
inline Mesh parametric(const std::function<Eigen::Vector3d(double, double)>& f, double u0, double u1, double v0, double v1, int n) {
  Mesh m;
  m.positions.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.positions.row(j * (n + 1) + i) = f(u0 + (u1 - u0) * i / n, v0 + (v1 - v0) * j / n).transpose();
    }
  }
  m.triangles.resize(2 * n * n, 3);
  int t = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      m.triangles.row(t++) << a, b, c;
      m.triangles.row(t++) << a, c, d;
    }
  }
  return m;
}

inline Mesh helicoid(double pitch, int n) {
  return parametric([pitch](double u, double v) { return Eigen::Vector3d(v * std::cos(u), v * std::sin(u), pitch * u); },
                    -1.5, 1.5, 0.2, 1.2, n);
}
inline Mesh extruded_wave(int n) {
  return parametric([](double u, double v) { return Eigen::Vector3d(u, v, 0.3 * std::sin(3 * u)); }, -1.5, 1.5, -1.5, 1.5, n);
}
inline Mesh bumpy(int n) {
  return parametric([](double u, double v) {
    return Eigen::Vector3d(u, v, 0.25 * std::exp(-((u - 0.3) * (u - 0.3) + v * v) * 4) - 0.2 * std::exp(-((u + 0.4) * (u + 0.4) + (v - 0.5) * (v - 0.5)) * 6) +
                                     0.1 * std::sin(2 * u + 3 * v));
  }, -1.5, 1.5, -1.5, 1.5, n);
}
/// A bulb of revolution about z (profile radius 1 + 0.4 sin(h)): a revolved, non-cylindrical surface.
inline Mesh bulb(int n) {
  return parametric([](double u, double h) {
    const double r = 1.0 + 0.4 * std::sin(2 * h);
    return Eigen::Vector3d(r * std::cos(u), r * std::sin(u), h);
  }, -3.0, 3.0, -1.2, 1.2, n);
}

}  // namespace turnstyle::test
