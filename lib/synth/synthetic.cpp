#include "turnstyle/synth/synthetic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <unordered_map>

#include "turnstyle/base/random.h"
#include "turnstyle/spectral/diffusion.h"

namespace turnstyle::synth {
namespace {

using Vec3 = Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

Mesh make_mesh(const std::vector<Vec3>& v, const std::vector<std::array<std::int32_t, 3>>& f) {
  Mesh m;
  m.positions.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.positions.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  m.triangles.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) {
    for (int k = 0; k < 3; ++k) m.triangles(static_cast<Eigen::Index>(i), k) = f[i][k];
  }
  return m;
}

std::vector<ProfilePoint> resample_profile(const std::vector<ProfilePoint>& p, int count) {
  std::vector<double> s(p.size(), 0.0);
  for (std::size_t i = 1; i < p.size(); ++i) {
    s[i] = s[i - 1] + std::hypot(p[i].radius - p[i - 1].radius, p[i].height - p[i - 1].height);
  }
  std::vector<ProfilePoint> out;
  std::size_t seg = 0;
  for (int i = 0; i < count; ++i) {
    const double t = s.back() * i / (count - 1);
    while (seg + 2 < p.size() && s[seg + 1] < t) ++seg;
    const double len = s[seg + 1] - s[seg];
    const double u = len > 0 ? std::clamp((t - s[seg]) / len, 0.0, 1.0) : 0.0;
    out.push_back({p[seg].radius + u * (p[seg + 1].radius - p[seg].radius),
                   p[seg].height + u * (p[seg + 1].height - p[seg].height)});
  }
  return out;
}

// Signed distance of the genus-g slab: rounded rectangle minus g discs, extruded, rounded.
double genus_slab_sdf(const Vec3& p, int genus) {
  const double hole_r = 0.3, corner_r = 0.3, half_thick = 0.25, round = 0.1;
  const double ax = genus * 0.5 + 0.15 + (genus == 0 ? 0.5 : 0.0), ay = 0.65;
  const double qx = std::abs(p.x()) - (ax - corner_r), qy = std::abs(p.y()) - (ay - corner_r);
  double d2 = std::hypot(std::max(qx, 0.0), std::max(qy, 0.0)) + std::min(std::max(qx, qy), 0.0) - corner_r;
  for (int i = 0; i < genus; ++i) {
    const double cx = i - (genus - 1) / 2.0;
    d2 = std::max(d2, -(std::hypot(p.x() - cx, p.y()) - hole_r));
  }
  const double wx = d2 + round, wz = std::abs(p.z()) - (half_thick - round);
  return std::min(std::max(wx, wz), 0.0) + std::hypot(std::max(wx, 0.0), std::max(wz, 0.0)) - round;
}

/// Marching tetrahedra (Kuhn subdivision of each cube, so neighbouring cells agree) of the
/// zero set of `sdf` over the box [lo, hi], then `smooth_iterations` rounds of umbrella
/// smoothing, each followed by Newton projection back onto the zero set.
Mesh marching_tetrahedra(const std::function<double(const Vec3&)>& sdf, const Vec3& lo, const Vec3& hi,
                         double cell, int smooth_iterations) {
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell)) + 1;
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell)) + 1;
  const int nz = static_cast<int>(std::ceil((hi.z() - lo.z()) / cell)) + 1;
  auto gid = [&](int i, int j, int k) { return (static_cast<std::int64_t>(k) * ny + j) * nx + i; };
  auto gpos = [&](std::int64_t g) {
    const std::int64_t i = g % nx, j = (g / nx) % ny, k = g / (static_cast<std::int64_t>(nx) * ny);
    return Vec3(lo.x() + i * cell, lo.y() + j * cell, lo.z() + k * cell);
  };
  std::vector<double> value(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        double v = sdf(gpos(gid(i, j, k)));
        if (std::abs(v) < 1e-9 * cell) v = 1e-9 * cell;  // no grid point exactly on the surface
        value[gid(i, j, k)] = v;
      }
    }
  }
  std::vector<Vec3> verts;
  std::vector<std::array<std::int32_t, 3>> faces;
  std::unordered_map<std::uint64_t, std::int32_t> edge_vertex;
  auto edge_point = [&](std::int64_t a, std::int64_t b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = static_cast<std::uint64_t>(a) * 0x100000000ULL + static_cast<std::uint64_t>(b);
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    const double t = value[a] / (value[a] - value[b]);
    verts.push_back(gpos(a) + t * (gpos(b) - gpos(a)));
    return edge_vertex[key] = static_cast<std::int32_t>(verts.size() - 1);
  };
  auto emit = [&](std::int32_t p, std::int32_t q, std::int32_t r, const Vec3& outward) {
    const Vec3 n = (verts[q] - verts[p]).cross(verts[r] - verts[p]);
    if (n.dot(outward) < 0) std::swap(q, r);
    faces.push_back({p, q, r});
  };
  static constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 3, 2, 7}, {0, 2, 6, 7},
                                      {0, 6, 4, 7}, {0, 4, 5, 7}, {0, 5, 1, 7}};
  for (int k = 0; k + 1 < nz; ++k) {
    for (int j = 0; j + 1 < ny; ++j) {
      for (int i = 0; i + 1 < nx; ++i) {
        std::int64_t c[8];
        for (int b = 0; b < 8; ++b) c[b] = gid(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
        for (const auto& tet : kTets) {
          std::int64_t in[4], out[4];
          int n_in = 0, n_out = 0;
          for (int t = 0; t < 4; ++t) {
            const std::int64_t g = c[tet[t]];
            if (value[g] < 0) in[n_in++] = g; else out[n_out++] = g;
          }
          if (n_in == 0 || n_out == 0) continue;
          Vec3 dir = Vec3::Zero();
          for (int t = 0; t < n_out; ++t) dir += gpos(out[t]) / n_out;
          for (int t = 0; t < n_in; ++t) dir -= gpos(in[t]) / n_in;
          if (n_in == 1) {
            emit(edge_point(in[0], out[0]), edge_point(in[0], out[1]), edge_point(in[0], out[2]), dir);
          } else if (n_out == 1) {
            emit(edge_point(out[0], in[0]), edge_point(out[0], in[1]), edge_point(out[0], in[2]), dir);
          } else {
            const std::int32_t ac = edge_point(in[0], out[0]), ad = edge_point(in[0], out[1]);
            const std::int32_t bd = edge_point(in[1], out[1]), bc = edge_point(in[1], out[0]);
            emit(ac, ad, bd, dir);
            emit(ac, bd, bc, dir);
          }
        }
      }
    }
  }
  // Umbrella smoothing with projection onto the isosurface.
  std::vector<std::vector<std::int32_t>> nbr(verts.size());
  for (const auto& f : faces) {
    for (int e = 0; e < 3; ++e) {
      nbr[f[e]].push_back(f[(e + 1) % 3]);
      nbr[f[(e + 1) % 3]].push_back(f[e]);
    }
  }
  for (auto& list : nbr) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  const double h = cell * 1e-3;
  for (int it = 0; it < smooth_iterations; ++it) {
    std::vector<Vec3> next(verts.size());
    for (std::size_t v = 0; v < verts.size(); ++v) {
      Vec3 avg = Vec3::Zero();
      for (auto w : nbr[v]) avg += verts[w];
      Vec3 p = nbr[v].empty() ? verts[v] : Vec3(avg / static_cast<double>(nbr[v].size()));
      for (int newton = 0; newton < 4; ++newton) {
        const double f = sdf(p);
        const Vec3 g((sdf(p + Vec3(h, 0, 0)) - sdf(p - Vec3(h, 0, 0))) / (2 * h),
                     (sdf(p + Vec3(0, h, 0)) - sdf(p - Vec3(0, h, 0))) / (2 * h),
                     (sdf(p + Vec3(0, 0, h)) - sdf(p - Vec3(0, 0, h))) / (2 * h));
        const double g2 = g.squaredNorm();
        if (g2 < 1e-12) break;
        p -= f * g / g2;
      }
      next[v] = p;
    }
    verts.swap(next);
  }
  return make_mesh(verts, faces);
}

}  // namespace

Mesh icosphere(int level, double radius) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<std::int32_t, 3>> f = {
      {0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
      {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> mid;
    auto midpoint = [&](std::int32_t a, std::int32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<std::int32_t>(v.size() - 1);
    };
    std::vector<std::array<std::int32_t, 3>> next;
    next.reserve(f.size() * 4);
    for (const auto& tri : f) {
      const std::int32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f.swap(next);
  }
  for (auto& p : v) p *= radius;
  return make_mesh(v, f);
}

Mesh uv_torus(double major_radius, double minor_radius, int nu, int nv) {
  std::vector<Vec3> v;
  std::vector<std::array<std::int32_t, 3>> f;
  for (int i = 0; i < nu; ++i) {
    const double u = 2 * kPi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double w = 2 * kPi * j / nv;
      const double rho = major_radius + minor_radius * std::cos(w);
      v.emplace_back(rho * std::cos(u), rho * std::sin(u), minor_radius * std::sin(w));
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::int32_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return make_mesh(v, f);
}

Mesh genus_surface(int genus, double cell) {
  genus = std::clamp(genus, 0, 8);
  const double ax = genus * 0.5 + 0.15 + (genus == 0 ? 0.5 : 0.0) + 2 * cell;
  const Vec3 lo(-ax, -0.65 - 2 * cell, -0.25 - 2 * cell), hi(ax, 0.65 + 2 * cell, 0.25 + 2 * cell);
  return marching_tetrahedra([genus](const Vec3& p) { return genus_slab_sdf(p, genus); }, lo, hi, cell, 6);
}

Mesh revolution_surface(const std::vector<ProfilePoint>& profile_in, int angular_samples,
                        int profile_samples, bool capped) {
  if (profile_in.size() < 2 || angular_samples < 3) return {};
  const std::vector<ProfilePoint> profile =
      profile_samples >= 2 ? resample_profile(profile_in, profile_samples) : profile_in;
  const double eps = 1e-12;
  std::vector<Vec3> v;
  std::vector<std::array<std::int32_t, 3>> f;
  const int n = angular_samples;
  // ring[i] = first vertex of ring i, or -(pole index + 1) for a pole.
  std::vector<std::int32_t> ring(profile.size());
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const bool end = i == 0 || i + 1 == profile.size();
    if (end && profile[i].radius <= eps) {
      v.emplace_back(0, 0, profile[i].height);
      ring[i] = -static_cast<std::int32_t>(v.size());
      continue;
    }
    const double r = std::max(profile[i].radius, eps);
    ring[i] = static_cast<std::int32_t>(v.size());
    for (int j = 0; j < n; ++j) {
      const double a = 2 * kPi * j / n;
      v.emplace_back(r * std::cos(a), r * std::sin(a), profile[i].height);
    }
  }
  auto at = [&](std::size_t i, int j) { return ring[i] + (j % n); };
  for (std::size_t i = 0; i + 1 < profile.size(); ++i) {
    const bool pole_lo = ring[i] < 0, pole_hi = ring[i + 1] < 0;
    for (int j = 0; j < n; ++j) {
      if (pole_lo && pole_hi) break;
      if (pole_lo) {
        f.push_back({-ring[i] - 1, at(i + 1, j + 1), at(i + 1, j)});
      } else if (pole_hi) {
        f.push_back({at(i, j), at(i, j + 1), -ring[i + 1] - 1});
      } else {
        f.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
        f.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
      }
    }
  }
  if (capped) {
    if (ring.front() >= 0) {
      v.emplace_back(0, 0, profile.front().height);
      const auto c = static_cast<std::int32_t>(v.size() - 1);
      for (int j = 0; j < n; ++j) f.push_back({c, at(0, j + 1), at(0, j)});
    }
    if (ring.back() >= 0) {
      v.emplace_back(0, 0, profile.back().height);
      const auto c = static_cast<std::int32_t>(v.size() - 1);
      const std::size_t last = profile.size() - 1;
      for (int j = 0; j < n; ++j) f.push_back({c, at(last, j), at(last, j + 1)});
    }
  }
  return make_mesh(v, f);
}

Mesh cylinder(double radius, double height, int angular_samples, int height_samples) {
  std::vector<ProfilePoint> p;
  for (int i = 0; i <= std::max(1, height_samples); ++i) p.push_back({radius, height * i / std::max(1, height_samples)});
  return revolution_surface(p, angular_samples, 0, true);
}

Mesh capsule(double radius, double height, int angular_samples, int height_samples) {
  std::vector<ProfilePoint> p;
  const int cap = std::max(2, angular_samples / 4);
  for (int i = 0; i <= cap; ++i) {
    const double a = -kPi / 2 + (kPi / 2) * i / cap;
    p.push_back({radius * std::cos(a), radius * std::sin(a)});
  }
  for (int i = 1; i < std::max(1, height_samples); ++i) p.push_back({radius, height * i / height_samples});
  for (int i = 0; i <= cap; ++i) {
    const double a = (kPi / 2) * i / cap;
    p.push_back({radius * std::cos(a), height + radius * std::sin(a)});
  }
  p.front().radius = 0.0;
  p.back().radius = 0.0;
  return revolution_surface(p, angular_samples, 0, false);
}

Mesh box(const Eigen::Vector3d& size, int n) {
  n = std::max(1, n);
  std::map<std::array<int, 3>, std::int32_t> ids;
  std::vector<Vec3> v;
  std::vector<std::array<std::int32_t, 3>> f;
  auto vertex = [&](std::array<int, 3> key) {
    auto it = ids.find(key);
    if (it != ids.end()) return it->second;
    v.emplace_back(size.x() * key[0] / n, size.y() * key[1] / n, size.z() * key[2] / n);
    return ids[key] = static_cast<std::int32_t>(v.size() - 1);
  };
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          std::array<std::int32_t, 4> q;
          const int corner[4][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}};
          for (int c = 0; c < 4; ++c) {
            std::array<int, 3> key{};
            key[axis] = side * n;
            key[u] = corner[c][0];
            key[w] = corner[c][1];
            q[c] = vertex(key);
          }
          // (u, w, axis) is right-handed, so (0,1,2) faces +axis; flip on the low side.
          if (side == 1) {
            f.push_back({q[0], q[1], q[2]});
            f.push_back({q[0], q[2], q[3]});
          } else {
            f.push_back({q[0], q[2], q[1]});
            f.push_back({q[0], q[3], q[2]});
          }
        }
      }
    }
  }
  return make_mesh(v, f);
}

Mesh bent_tube(double tube_radius, double bend_radius, double angle, int along, int around) {
  std::vector<Vec3> v;
  std::vector<std::array<std::int32_t, 3>> f;
  for (int i = 0; i <= along; ++i) {
    const double u = angle * i / along;
    const Vec3 centre(bend_radius * std::cos(u), bend_radius * std::sin(u), 0);
    const Vec3 out(std::cos(u), std::sin(u), 0);
    for (int j = 0; j < around; ++j) {
      const double w = 2 * kPi * j / around;
      v.push_back(centre + tube_radius * (std::cos(w) * out + std::sin(w) * Vec3::UnitZ()));
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::int32_t>(i * around + (j % around)); };
  for (int i = 0; i < along; ++i) {
    for (int j = 0; j < around; ++j) {
      f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  const auto c0 = static_cast<std::int32_t>(v.size());
  v.emplace_back(bend_radius, 0, 0);
  const auto c1 = static_cast<std::int32_t>(v.size());
  v.emplace_back(bend_radius * std::cos(angle), bend_radius * std::sin(angle), 0);
  for (int j = 0; j < around; ++j) {
    f.push_back({c0, id(0, j), id(0, j + 1)});
    f.push_back({c1, id(along, j + 1), id(along, j)});
  }
  return make_mesh(v, f);
}

Mesh rectangle(double a, double b, int nx, int ny) {
  std::vector<Vec3> v;
  std::vector<std::array<std::int32_t, 3>> f;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) v.emplace_back(a * i / nx, b * j / ny, 0.0);
  }
  auto id = [&](int i, int j) { return static_cast<std::int32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return make_mesh(v, f);
}

Tentacles tentacles(const std::vector<double>& lengths, int level, std::uint64_t seed, double width) {
  Tentacles out;
  out.mesh = icosphere(level, 1.0);
  const int k = static_cast<int>(lengths.size());
  // Well-spread directions: a Fibonacci lattice on the sphere, randomly rotated.
  const Eigen::Matrix3d R = random_similarity(seed, 0.0, 1.0, 1.0).rotation;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < k; ++i) {
    const double z = k == 1 ? 1.0 : 1.0 - 2.0 * (i + 0.5) / k;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    out.directions.push_back(R * Vec3(r * std::cos(golden * i), r * std::sin(golden * i), z));
  }
  for (Eigen::Index v = 0; v < out.mesh.num_vertices(); ++v) {
    const Vec3 x = out.mesh.positions.row(v).transpose().normalized();
    double radius = 1.0;
    for (int i = 0; i < k; ++i) {
      const double angle = std::acos(std::clamp(x.dot(out.directions[i]), -1.0, 1.0));
      radius += lengths[i] * std::exp(-(angle / width) * (angle / width));
    }
    out.mesh.positions.row(v) = (radius * x).transpose();
  }
  for (int i = 0; i < k; ++i) {
    Eigen::Index best = 0;
    (out.mesh.positions * out.directions[i]).maxCoeff(&best);
    out.tips.push_back(static_cast<std::int32_t>(best));
  }
  return out;
}

Mesh bumpy_sphere(std::int64_t vertices, std::uint64_t seed) {
  Rng rng(seed);
  std::array<Vec3, 6> k;
  std::array<double, 6> phase;
  for (int i = 0; i < 6; ++i) {
    k[i] = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized() * rng.uniform(2.0, 5.0);
    phase[i] = rng.uniform(0, 2 * kPi);
  }
  auto sdf = [&](const Vec3& p) {
    double r = 1.0;
    for (int i = 0; i < 6; ++i) r += 0.025 * std::sin(k[i].dot(p) + phase[i]);
    return p.norm() - r;
  };
  // Marching tetrahedra gives about 4.8 vertices per cell² of surface; the area is ≈ 4π.
  const double cell = std::sqrt(4.8 * 4 * kPi / static_cast<double>(std::max<std::int64_t>(vertices, 100)));
  const double reach = 1.2 + 2 * cell;
  return marching_tetrahedra(sdf, Vec3::Constant(-reach), Vec3::Constant(reach), cell, 4);
}

Mesh add_vertex_noise(const Mesh& mesh, double sigma, std::uint64_t seed) {
  Rng rng(seed);
  Mesh out = mesh;
  for (Eigen::Index i = 0; i < out.positions.rows(); ++i) {
    for (int d = 0; d < 3; ++d) out.positions(i, d) += sigma * rng.normal();
  }
  return out;
}

Similarity random_similarity(std::uint64_t seed, double max_translation, double min_scale, double max_scale) {
  Rng rng(seed);
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  q.normalize();
  Similarity s;
  s.rotation = q.toRotationMatrix();
  for (int d = 0; d < 3; ++d) s.translation(d) = rng.uniform(-max_translation, max_translation);
  s.scale = rng.uniform(min_scale, max_scale);
  return s;
}

Mesh transform_mesh(const Mesh& mesh, const Similarity& transform) {
  Mesh out = mesh;
  for (Eigen::Index i = 0; i < out.positions.rows(); ++i) {
    out.positions.row(i) = transform.apply(mesh.positions.row(i).transpose()).transpose();
  }
  return out;
}

Mesh faceted(const Mesh& mesh) {
  Mesh out;
  out.positions.resize(3 * mesh.num_faces(), 3);
  out.triangles.resize(mesh.num_faces(), 3);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      out.positions.row(3 * f + k) = mesh.positions.row(mesh.triangles(f, k));
      out.triangles(f, k) = static_cast<std::int32_t>(3 * f + k);
    }
  }
  return out;
}

Mesh with_inner_wall(const Mesh& mesh, double inner) {
  const Eigen::Index n = mesh.num_vertices(), m = mesh.num_faces();
  Mesh out;
  out.positions.resize(2 * n, 3);
  out.positions.topRows(n) = mesh.positions;
  out.positions.bottomRows(n) = mesh.positions;
  out.positions.bottomRows(n).leftCols(2) *= inner;
  out.triangles.resize(2 * m, 3);
  out.triangles.topRows(m) = mesh.triangles;
  for (Eigen::Index f = 0; f < m; ++f) {
    const auto shift = static_cast<std::int32_t>(n);
    out.triangles.row(m + f) << mesh.triangles(f, 0) + shift, mesh.triangles(f, 2) + shift, mesh.triangles(f, 1) + shift;
  }
  return out;
}

const char* chess_piece_name(ChessPiece piece) {
  switch (piece) {
    case ChessPiece::kPawn: return "pawn";
    case ChessPiece::kRook: return "rook";
    case ChessPiece::kBishop: return "bishop";
    case ChessPiece::kQueen: return "queen";
    case ChessPiece::kKing: return "king";
  }
  return "?";
}

ChessStyle random_chess_style(std::uint64_t seed, bool outlier) {
  Rng rng(seed * 0x9E3779B97F4A7C15ULL + 3);
  ChessStyle s;
  s.base_radius = rng.uniform(0.40, 0.54);
  s.base_height = rng.uniform(0.07, 0.16);
  s.stepped_base = rng.uniform() < 0.5;
  s.stem_bottom = rng.uniform(0.17, 0.27);
  s.stem_taper = rng.uniform(0.5, 0.85);
  s.collar = rng.uniform(1.2, 1.7);
  s.collar_thickness = rng.uniform(0.025, 0.06);
  s.proportion = rng.uniform(0.85, 1.15);
  s.head_scale = rng.uniform(0.75, 1.3);
  s.outlier = outlier;
  // Each function's height varies by ±10 % between sets, as the real sets' do (synthetic.h),
  // and its head by ±12 %; heights stay in the order of the functions.
  for (std::size_t f = 1; f < s.height_ratio.size(); ++f) s.height_ratio[f] = rng.uniform(0.9, 1.1);
  for (double& h : s.head_ratio) h = rng.uniform(0.88, 1.12);
  return s;
}

namespace {

/// Appends an arc of the circle (centre (0, cy), radii rx, ry) from angle a0 to a1 (radians,
/// 0 = pointing outward, π/2 = up).
void append_arc(std::vector<ProfilePoint>& p, double cy, double rx, double ry, double a0, double a1, int steps) {
  for (int i = 1; i <= steps; ++i) {
    const double a = a0 + (a1 - a0) * i / steps;
    p.push_back({std::max(0.0, rx * std::cos(a)), cy + ry * std::sin(a)});
  }
}

}  // namespace

std::vector<ProfilePoint> chess_profile(ChessPiece piece, const ChessStyle& st) {
  constexpr double kPi = std::numbers::pi;
  const std::array<double, kChessPieces> heights = {1.0, 1.12, 1.45, 1.7, 1.9};
  const auto f = static_cast<std::size_t>(piece);
  double H = heights[f] * st.height_ratio[f] * st.proportion;
  if (f > 0) H = std::max(H, 1.04 * heights[f - 1] * st.height_ratio[f - 1] * st.proportion);
  const double hs = st.head_scale * st.head_ratio[f];
  std::vector<ProfilePoint> p = {{0.0, 0.0}};
  double y = 0.0, r_top = 0.0;
  if (st.outlier) {
    // A bulbous body up to the head: the "babushka" kind.
    p.push_back({st.base_radius * 0.8, 0.0});
    append_arc(p, 0.28 * H, st.base_radius * 0.95, 0.28 * H, -kPi / 2 + 0.6, kPi / 2 - 0.5, 12);
    y = p.back().height;
    r_top = p.back().radius;
  } else {
    const double rb = st.base_radius, hb = st.base_height;
    p.push_back({rb, 0.0});
    p.push_back({rb, 0.55 * hb});
    if (st.stepped_base) {
      p.push_back({0.82 * rb, 0.65 * hb});
      p.push_back({0.82 * rb, hb});
    } else {
      p.push_back({0.9 * rb, hb});
    }
    y = 1.25 * hb;
    p.push_back({st.stem_bottom, y});
    // The stem rises to the collar, tapering.
    const double collar_y = std::max(y + 0.1, (piece == ChessPiece::kPawn ? 0.5 : 0.6) * H - 0.1 * hs);
    r_top = st.stem_bottom * st.stem_taper;
    p.push_back({0.5 * (st.stem_bottom + r_top) - 0.01, 0.5 * (y + collar_y)});
    p.push_back({r_top, collar_y});
    const double rc = r_top * st.collar;
    p.push_back({rc, collar_y + 0.01});
    p.push_back({rc, collar_y + 0.01 + st.collar_thickness});
    y = collar_y + 0.02 + st.collar_thickness;
    p.push_back({r_top * 0.95, y});
  }
  switch (piece) {
    case ChessPiece::kPawn: {
      const double rr = 0.17 * hs;
      append_arc(p, H - rr, rr, rr, -kPi / 2 + 0.7, kPi / 2, 10);
      break;
    }
    case ChessPiece::kRook: {
      // A tower: flaring walls, a rim and a shallow cup on top.
      const double rt = 0.27 * hs;
      p.push_back({rt * 0.85, H - 0.2 * hs});
      p.push_back({rt, H - 0.12 * hs});
      p.push_back({rt, H});
      p.push_back({rt * 0.7, H});
      p.push_back({rt * 0.7, H - 0.05 * hs});
      p.push_back({0.0, H - 0.05 * hs});
      break;
    }
    case ChessPiece::kBishop: {
      // A mitre (pointed ellipsoid) and a small ball.
      const double ball = 0.05 * hs, my = H - 2 * ball - 0.22 * hs;
      append_arc(p, my, 0.15 * hs, 0.2 * hs, -kPi / 2 + 0.5, kPi / 2 - 0.35, 10);
      p.push_back({0.02, H - 2 * ball});
      append_arc(p, H - ball, ball, ball, -kPi / 2 + 0.4, kPi / 2, 6);
      break;
    }
    case ChessPiece::kQueen:
    case ChessPiece::kKing: {
      // A crown flaring out to a coronet; the queen's is topped by a ball, the king's by a
      // finial: a short pillar with a disc standing for the cross.
      const bool king = piece == ChessPiece::kKing;
      const double top = king ? H - 0.2 * hs : H - 0.1 * hs;
      p.push_back({0.24 * hs, top - 0.05 * hs});
      p.push_back({0.26 * hs, top});
      p.push_back({0.12 * hs, top - 0.01});
      if (king) {
        p.push_back({0.045 * hs, top + 0.02});
        p.push_back({0.045 * hs, H - 0.1 * hs});
        p.push_back({0.12 * hs, H - 0.09 * hs});
        p.push_back({0.12 * hs, H - 0.06 * hs});
        p.push_back({0.045 * hs, H - 0.05 * hs});
        p.push_back({0.045 * hs, H});
        p.push_back({0.0, H});
      } else {
        append_arc(p, H - 0.055 * hs, 0.055 * hs, 0.055 * hs, -kPi / 2 + 0.3, kPi / 2, 6);
      }
      break;
    }
  }
  p.back().radius = 0.0;
  return p;
}

namespace {

/// The surface of a piece: one surface of revolution, or for the pawn of a `separate_head`
/// style two closed parts — the body, whose neck runs to where the one-part pawn's ball begins
/// and on inside the ball to its centre, and the ball — with the one-part pawn's silhouette.
Mesh chess_piece_surface(ChessPiece piece, const ChessStyle& st, int angular, int profile) {
  std::vector<ProfilePoint> full = chess_profile(piece, st);
  if (!st.separate_head || st.outlier || piece != ChessPiece::kPawn) return revolution_surface(full, angular, profile);
  constexpr int kBallArc = 10;  // the points chess_profile's pawn head appends
  const double top = full.back().height, rr = 0.17 * st.head_scale;
  std::vector<ProfilePoint> body(full.begin(), full.end() - kBallArc);
  // chess_profile's ball arc runs from −π/2 + 0.7 to π/2; its first point, where the stem's
  // line meets the ball, is one step in.
  const double joint = 0.7 + (std::numbers::pi - 0.7) / kBallArc;
  body.push_back({rr * std::sin(joint), top - rr - rr * std::cos(joint)});
  body.push_back({0.5 * rr * std::sin(joint), top - rr});
  body.push_back({0.0, top - rr});
  std::vector<ProfilePoint> ball = {{0.0, top - 2 * rr}};
  append_arc(ball, top - rr, rr, rr, -std::numbers::pi / 2, std::numbers::pi / 2, 16);
  ball.back().radius = 0.0;
  return concatenate(revolution_surface(body, angular, profile), revolution_surface(ball, angular, std::max(8, profile / 4)));
}

}  // namespace

Mesh scanned_chess_piece(ChessPiece piece, const ChessStyle& style, std::uint64_t seed, int holes) {
  Rng rng(seed);
  const int angular = 48 + static_cast<int>(rng.below(49));
  const int profile = 160 + static_cast<int>(rng.below(161));
  // Pieces of one real set are not made to one specification: each piece's style parameters
  // vary by a few per cent.
  ChessStyle own = style;
  for (double* v : {&own.base_radius, &own.base_height, &own.stem_bottom, &own.stem_taper, &own.collar, &own.proportion, &own.head_scale}) {
    *v *= 1.0 + 0.05 * (2.0 * rng.uniform() - 1.0);
  }
  Mesh m = chess_piece_surface(piece, own, angular, profile);
  const double height = m.positions.col(2).maxCoeff() - m.positions.col(2).minCoeff();
  m = add_vertex_noise(m, 0.0015 * height, rng.next_u64());
  // Holes: drop the faces within a small radius of random vertices on the side.
  std::vector<bool> keep(static_cast<std::size_t>(m.num_faces()), true);
  for (int h = 0; h < holes; ++h) {
    const Eigen::Vector3d c = m.positions.row(static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(m.num_vertices()))));
    for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
      const Eigen::Vector3d centroid = (m.positions.row(m.triangles(f, 0)) + m.positions.row(m.triangles(f, 1)) + m.positions.row(m.triangles(f, 2))) / 3.0;
      if ((centroid - c).norm() < 0.02 * height) keep[static_cast<std::size_t>(f)] = false;
    }
  }
  Triangles kept(std::count(keep.begin(), keep.end(), true), 3);
  for (Eigen::Index f = 0, k = 0; f < m.num_faces(); ++f) {
    if (keep[static_cast<std::size_t>(f)]) kept.row(k++) = m.triangles.row(f);
  }
  m.triangles = kept;
  return transform_mesh(m, random_similarity(rng.next_u64(), 5.0, 0.5, 2.0));
}

const char* tooth_type_name(ToothType type) {
  static constexpr const char* kNames[kToothTypes] = {"7M", "6M", "6m", "5P", "4P", "4p", "3C", "1I", "1i", "2i"};
  return kNames[static_cast<int>(type)];
}

MouthStyle random_mouth_style(std::uint64_t seed) {
  Rng rng(seed * 0xD1B54A32D192ED03ULL + 5);
  MouthStyle m;
  m.cusp_sharpness = rng.uniform(0.75, 1.35);
  m.width = rng.uniform(0.9, 1.1);
  m.depth = rng.uniform(0.9, 1.1);
  m.height = rng.uniform(0.88, 1.12);
  m.cusp_height = rng.uniform(0.7, 1.3);
  m.roughness = rng.uniform(0.0, 0.012);
  m.wear = rng.uniform(0.0, 0.45);
  m.texture_seed = rng.next_u64();
  return m;
}

namespace {

struct Cusp {
  double x, y, height, width;
};

/// Ellipsoid semi-axes and occlusal cusps of a tooth type (crown units, before style).
void tooth_layout(ToothType t, Eigen::Vector3d& axes, std::vector<Cusp>& cusps, bool& incisal_edge) {
  incisal_edge = false;
  switch (t) {
    case ToothType::k7M:
      axes = {0.95, 0.9, 0.62};
      cusps = {{0.42, 0.38, 0.28, 0.26}, {-0.4, 0.42, 0.24, 0.25}, {0.45, -0.36, 0.22, 0.24}, {-0.35, -0.4, 0.16, 0.22}};
      break;
    case ToothType::k6M:
      axes = {1.0, 0.95, 0.64};
      cusps = {{0.45, 0.4, 0.3, 0.27}, {-0.42, 0.42, 0.27, 0.26}, {0.44, -0.4, 0.26, 0.25}, {-0.4, -0.42, 0.22, 0.24}};
      break;
    case ToothType::k6m:
      axes = {1.1, 0.85, 0.6};
      cusps = {{0.55, 0.35, 0.26, 0.22}, {0.0, 0.4, 0.25, 0.22}, {-0.55, 0.3, 0.2, 0.2}, {0.5, -0.35, 0.22, 0.22}, {-0.3, -0.38, 0.2, 0.21}};
      break;
    case ToothType::k5P:
      axes = {0.62, 0.85, 0.72};
      cusps = {{0.0, 0.42, 0.3, 0.24}, {0.02, -0.4, 0.26, 0.24}};
      break;
    case ToothType::k4P:
      axes = {0.66, 0.88, 0.74};
      cusps = {{0.05, 0.44, 0.34, 0.23}, {-0.04, -0.42, 0.22, 0.24}};
      break;
    case ToothType::k4p:
      axes = {0.62, 0.7, 0.76};
      cusps = {{0.06, 0.3, 0.38, 0.24}, {-0.05, -0.38, 0.12, 0.2}};
      break;
    case ToothType::k3C:
      axes = {0.58, 0.62, 1.0};
      cusps = {{0.08, 0.05, 0.45, 0.28}};
      break;
    case ToothType::k1I:
      axes = {0.85, 0.42, 0.95};
      cusps = {{0.35, 0.0, 0.06, 0.2}, {-0.3, 0.0, 0.05, 0.2}};
      incisal_edge = true;
      break;
    case ToothType::k1i:
      axes = {0.5, 0.38, 0.9};
      cusps = {{0.12, 0.0, 0.05, 0.18}};
      incisal_edge = true;
      break;
    case ToothType::k2i:
      axes = {0.56, 0.4, 0.92};
      cusps = {{0.18, 0.0, 0.06, 0.18}, {-0.2, 0.0, 0.03, 0.16}};
      incisal_edge = true;
      break;
  }
}

}  // namespace

Mesh tooth_crown(ToothType type, const MouthStyle& style, bool mirror, int resolution) {
  constexpr double kPi = std::numbers::pi;
  Mesh m;
  if (resolution == 0) {
    m = icosphere(4);
  } else {
    std::vector<ProfilePoint> semicircle;
    for (int i = 0; i <= 40; ++i) {
      const double a = -kPi / 2 + kPi * i / 40;
      semicircle.push_back({std::cos(a), std::sin(a)});
    }
    semicircle.front().radius = semicircle.back().radius = 0.0;
    m = revolution_surface(semicircle, 72);
  }
  Eigen::Vector3d axes = Eigen::Vector3d::Ones();
  std::vector<Cusp> cusps;
  bool incisal = false;
  tooth_layout(type, axes, cusps, incisal);
  axes = axes.cwiseProduct(Eigen::Vector3d(style.width, style.depth, style.height));
  double wear = style.wear;
  if (mirror) {
    // The other side: alike, not equal (MouthStyle::side_variation).
    Rng side(style.texture_seed * 0x9E3779B97F4A7C15ULL + 101 + static_cast<std::uint64_t>(type));
    const double v = style.side_variation;
    for (Cusp& c : cusps) {
      c.x += 0.25 * v * side.uniform(-1.0, 1.0);
      c.y += 0.25 * v * side.uniform(-1.0, 1.0);
      c.height *= 1.0 + v * side.uniform(-1.0, 1.0);
      c.width *= 1.0 + v * side.uniform(-1.0, 1.0);
    }
    wear = std::clamp(wear * (1.0 + 2.0 * v * side.uniform(-1.0, 1.0)), 0.0, 0.9);
  }
  // Ripple: a few fixed random plane waves per mouth side (one pattern for both sides when they
  // are mirror copies).
  Rng rng(mirror && style.side_variation > 0 ? style.texture_seed ^ 0x5DEECE66DULL : style.texture_seed);
  struct Wave {
    Eigen::Vector3d k;
    double phase;
  };
  std::vector<Wave> waves;
  for (int i = 0; i < 6; ++i) {
    Eigen::Vector3d k(rng.normal(), rng.normal(), rng.normal());
    waves.push_back({k.normalized() * rng.uniform(9.0, 16.0), rng.uniform(0, 2 * kPi)});
  }
  const double relief_cap = 1.0 - wear;
  for (Eigen::Index v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3d n = m.positions.row(v).normalized();
    Eigen::Vector3d p = n.cwiseProduct(axes);
    if (n.z() > 0) {
      // Occlusal relief, fading out towards the equator.
      const double fade = std::pow(n.z(), 0.7);
      double relief = 0;
      for (const Cusp& c : cusps) {
        const double w = c.width / style.cusp_sharpness;
        const double d2 = std::pow(n.x() - c.x, 2) + std::pow(n.y() - c.y, 2);
        relief = std::max(relief, c.height * std::exp(-d2 / (2 * w * w)));
      }
      if (incisal) relief = std::max(relief, 0.3 * std::exp(-n.y() * n.y() / (2 * 0.06 / style.cusp_sharpness)));
      relief = std::min(relief * style.cusp_height, 0.45 * relief_cap);  // wear flattens the tips
      p.z() += fade * relief * axes.z();
    }
    double ripple = 0;
    for (const Wave& w : waves) ripple += std::sin(w.k.dot(n) + w.phase);
    p += n * (style.roughness * ripple / std::sqrt(static_cast<double>(waves.size())));
    m.positions.row(v) = p;
  }
  if (mirror) {
    m.positions.col(0) *= -1.0;
    m.triangles.col(1).swap(m.triangles.col(2));
  }
  return m;
}

ShapeFeatures synthetic_shape_features(int style, int function, const FeatureOptions& options, std::uint64_t seed, std::uint64_t scan) {
  // Three generators: the function's profile, the style's change of it, the shape's noise.
  Rng function_rng(seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(function) * 2 + 1);
  Rng style_rng(seed * 0xC2B2AE3D27D4EB4FULL + static_cast<std::uint64_t>(style) * 2 + 1);
  Rng noise((seed + scan * 0xD6E8FEB86659FD93ULL) ^ (static_cast<std::uint64_t>(style) << 32) ^ static_cast<std::uint64_t>(function) ^
            0x5851F42D4C957F2DULL);
  ShapeFeatures f;
  f.symmetry_score = 0.9 + 0.05 * noise.uniform();
  if (options.outline) {
    // r(t) = base + three bumps (the function's), scaled and with one extra bump (the style's).
    double centre[3], width[3], height[3];
    for (int b = 0; b < 3; ++b) centre[b] = function_rng.uniform(0.1, 0.9), width[b] = function_rng.uniform(0.04, 0.15), height[b] = function_rng.uniform(0.05, 0.3);
    const double scale = 1.0 + 0.15 * style_rng.normal(), style_centre = style_rng.uniform(0.1, 0.9), style_height = 0.05 * style_rng.normal();
    Curve c(options.outline_samples, 2);
    for (Eigen::Index i = 0; i < c.rows(); ++i) {
      const double t = static_cast<double>(i) / static_cast<double>(c.rows() - 1);
      double r = 0.15;
      for (int b = 0; b < 3; ++b) r += height[b] * std::exp(-0.5 * std::pow((t - centre[b]) / width[b], 2));
      r = r * scale + style_height * std::exp(-0.5 * std::pow((t - style_centre) / 0.08, 2)) + 0.004 * noise.normal();
      c(i, 0) = std::max(r, 0.01);
      c(i, 1) = t;
    }
    f.outline = c;
  }
  if (options.descriptors) {
    // Row k: a bump at the function's position, moved by the style's shift, normalized.
    DescriptorSet d;
    d.bins = options.descriptor_bins;
    d.first.resize(kDescriptorCount, d.bins);
    const double shift = 0.06 * style_rng.normal();
    for (int k = 0; k < kDescriptorCount; ++k) {
      const double mu = function_rng.uniform(0.2, 0.8) + shift, sigma = 0.12;
      for (int b = 0; b < d.bins; ++b) {
        const double x = (b + 0.5) / d.bins;
        d.first(k, b) = std::exp(-0.5 * std::pow((x - mu) / sigma, 2)) * (1.0 + 0.1 * noise.normal()) + 1e-3;
      }
      d.first.row(k) /= d.first.row(k).sum();
    }
    d.second = d.first;
    for (Eigen::Index k = 0; k < d.second.rows(); ++k) {
      for (Eigen::Index b = 0; b < d.second.cols(); ++b) d.second(k, b) = std::max(0.0, d.second(k, b) * (1.0 + 0.03 * noise.normal()));
      d.second.row(k) /= d.second.row(k).sum();
    }
    d.first = round_to_histogram_grid(d.first);  // as compute_descriptors leaves them
    d.second = round_to_histogram_grid(d.second);
    f.descriptors = d;
  }
  if (options.spectral) {
    const double growth = function_rng.uniform(0.8, 1.2) * (1.0 + 0.05 * style_rng.normal());
    Eigen::VectorXd dna(options.shape_dna_count);
    for (Eigen::Index i = 0; i < dna.size(); ++i) dna(i) = static_cast<double>(i + 1) * growth * (1.0 + 0.01 * noise.normal());
    f.shape_dna = dna;
    // Log-quantiles rising within each time, their spread set by the function and the style.
    const double spread = function_rng.uniform(0.5, 1.5) * (1.0 + 0.05 * style_rng.normal());
    Eigen::VectorXd adf(kAdfSignatureSize);
    for (Eigen::Index i = 0; i < adf.size(); ++i) {
      const double q = (static_cast<double>(i % kAdfSignatureQuantiles) + 0.5) / kAdfSignatureQuantiles - 0.5;
      adf(i) = spread * q + 0.02 * noise.normal();
    }
    f.adf_signature = adf;
  }
  return f;
}

}  // namespace turnstyle::synth
