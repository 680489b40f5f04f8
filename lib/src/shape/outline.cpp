#include "turnstyle/shape/outline.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "turnstyle/mesh/normalize.h"
#include "turnstyle/mesh/sampling.h"

namespace turnstyle {
namespace {

using Vec3 = Eigen::Vector3d;

struct FaceData {
  std::vector<Vec3> centre, normal;
  std::vector<double> area;
};

FaceData face_data(const Mesh& mesh) {
  FaceData d;
  const auto normals = face_normals(mesh);
  const Eigen::VectorXd areas = face_areas(mesh);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    if (!(areas(f) > 0.0) || normals.row(f).squaredNorm() < 0.5) continue;
    d.centre.push_back((mesh.positions.row(mesh.triangles(f, 0)) + mesh.positions.row(mesh.triangles(f, 1)) +
                        mesh.positions.row(mesh.triangles(f, 2))).transpose() / 3.0);
    d.normal.push_back(normals.row(f).transpose());
    d.area.push_back(areas(f));
  }
  return d;
}

/// The PCA axis whose variance is farthest from the other two (relative gap).
Vec3 isolated_pca_axis(const PcaFrame& frame) {
  const Vec3& v = frame.variances;
  double best = -1;
  int arg = 0;
  for (int i = 0; i < 3; ++i) {
    const double gap = std::min(std::abs(v(i) - v((i + 1) % 3)), std::abs(v(i) - v((i + 2) % 3))) / (v.sum() + 1e-300);
    if (gap > best) best = gap, arg = i;
  }
  return frame.axes.col(arg);
}

/// One weighted line-complex fit: returns direction and closest-to-origin point of the axis
/// (coordinates relative to `origin`), preferring the candidate closest to `previous` when
/// the fit is ambiguous (spheres, cylinders' caps).
bool fit_axis(const FaceData& fd, const std::vector<double>& w, const Vec3& origin, const Vec3& previous, Vec3& d, Vec3& c) {
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t f = 0; f < fd.area.size(); ++f) {
    if (w[f] <= 0) continue;
    const Vec3 p = fd.centre[f] - origin;
    Eigen::Matrix<double, 6, 1> g;
    g << fd.normal[f].cross(p), -fd.normal[f];
    Q += w[f] * g * g.transpose();
  }
  const Eigen::Matrix3d Qdd = Q.topLeftCorner<3, 3>(), Qdm = Q.topRightCorner<3, 3>(), Qmm = Q.bottomRightCorner<3, 3>();
  Eigen::FullPivLU<Eigen::Matrix3d> lu(Qmm);
  if (lu.rank() < 3) return false;  // all normals parallel: no axis (a plane)
  const Eigen::Matrix3d S = Qdd - Qdm * lu.solve(Qdm.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (S + S.transpose()));
  const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(0.0);
  int arg = 0;
  // Ambiguous when another eigenvalue is close to the smallest: take the one nearest `previous`.
  double best_align = std::abs(eig.eigenvectors().col(0).dot(previous));
  for (int i = 1; i < 3; ++i) {
    if (ev(i) <= 4.0 * ev(0) + 1e-12 * ev(2)) {
      const double align = std::abs(eig.eigenvectors().col(i).dot(previous));
      if (align > best_align) best_align = align, arg = i;
    }
  }
  d = eig.eigenvectors().col(arg).normalized();
  const Vec3 m = -lu.solve(Qdm.transpose() * d);
  c = d.cross(m);
  return d.allFinite() && c.allFinite();
}

double symmetry_score(const Mesh& mesh, const Vec3& point, const Vec3& dir, double height, const AxisOptions& options) {
  auto samples = sample_surface(mesh, options.score_samples, options.seed);
  if (!samples.ok() || height <= 0) return 0.0;
  constexpr int kSlices = 24, kSectors = 24;
  const Vec3 e1 = dir.unitOrthogonal(), e2 = dir.cross(e1);
  std::vector<double> rmax(kSlices * kSectors, -1.0);
  for (Eigen::Index s = 0; s < samples->positions.rows(); ++s) {
    const Vec3 q = samples->positions.row(s).transpose() - point;
    const double h = q.dot(dir) / height;
    const Vec3 radial = q - q.dot(dir) * dir;
    const int slice = std::clamp(static_cast<int>(h * kSlices), 0, kSlices - 1);
    const double angle = std::atan2(radial.dot(e2), radial.dot(e1));
    const int sector = std::clamp(static_cast<int>((angle + M_PI) / (2 * M_PI) * kSectors), 0, kSectors - 1);
    double& r = rmax[slice * kSectors + sector];
    r = std::max(r, radial.norm());
  }
  std::vector<double> cv;
  for (int sl = 0; sl < kSlices; ++sl) {
    double sum = 0, sum2 = 0;
    int filled = 0;
    for (int se = 0; se < kSectors; ++se) {
      const double r = rmax[sl * kSectors + se];
      if (r < 0) continue;
      sum += r;
      sum2 += r * r;
      ++filled;
    }
    if (filled < kSectors / 2) continue;
    const double mean = sum / filled;
    if (mean < 0.02 * height) continue;  // too close to the axis to say anything
    cv.push_back(std::sqrt(std::max(0.0, sum2 / filled - mean * mean)) / mean);
  }
  if (cv.empty()) return 0.0;
  std::nth_element(cv.begin(), cv.begin() + static_cast<std::ptrdiff_t>(cv.size() / 2), cv.end());
  const double a = cv[cv.size() / 2];
  return std::exp(-(a / 0.05) * (a / 0.05));
}

}  // namespace

Result<SymmetryAxis> symmetry_axis(const Mesh& mesh, const AxisOptions& options) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  const FaceData fd = face_data(mesh);
  if (fd.area.size() < 4) return Status(ErrorCode::kDegenerateInput, "symmetry axis: fewer than 4 non-degenerate faces");
  const PcaFrame frame = pca_frame(mesh);
  const double size = std::sqrt(frame.variances.sum());
  if (!(size > 0)) return Status(ErrorCode::kDegenerateInput, "symmetry axis: the mesh has no extent");
  const Vec3 origin = frame.centre;
  Vec3 d = isolated_pca_axis(frame), c = Vec3::Zero();
  std::vector<double> w(fd.area);
  SymmetryAxis axis;
  for (int it = 0; it < options.max_iterations; ++it) {
    Vec3 nd, nc;
    if (!fit_axis(fd, w, origin, d, nd, nc)) break;
    const bool converged = std::abs(nd.dot(d)) > 1 - 1e-12 && (nc - c).norm() < 1e-9 * size;
    d = nd;
    c = nc;
    axis.refinement_iterations = it + 1;
    if (converged) break;
    // Tukey weights on sin(out-of-meridian angle) = ((p − c) × d)·n / |(p − c) × d|.
    for (std::size_t f = 0; f < fd.area.size(); ++f) {
      const Vec3 q = fd.centre[f] - origin - c;
      const Vec3 qd = q.cross(d);
      const double r = qd.norm();
      if (r < 0.01 * size) {
        w[f] = 0;
        continue;
      }
      const double rho = std::abs(qd.dot(fd.normal[f])) / r / 0.3;
      w[f] = rho < 1 ? fd.area[f] * (1 - rho * rho) * (1 - rho * rho) : 0.0;
    }
  }
  // Extent along the axis and the base rule.
  const Vec3 p0 = origin + c;
  double lo = INFINITY, hi = -INFINITY;
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    const double h = (mesh.positions.row(v).transpose() - p0).dot(d);
    lo = std::min(lo, h);
    hi = std::max(hi, h);
  }
  const double height = hi - lo;
  if (!(height > 0)) return Status(ErrorCode::kDegenerateInput, "symmetry axis: the mesh is flat along its axis");
  double end_score[2] = {0, 0};
  for (std::size_t f = 0; f < fd.area.size(); ++f) {
    const Vec3 q = fd.centre[f] - p0;
    const double h = (q.dot(d) - lo) / height;
    const double r = (q - q.dot(d) * d).norm();
    const double flat = std::pow(std::abs(fd.normal[f].dot(d)), 4);
    if (h < 0.1) end_score[0] += fd.area[f] * r * flat;
    if (h > 0.9) end_score[1] += fd.area[f] * r * flat;
  }
  if (end_score[1] > end_score[0]) {
    d = -d;
    std::swap(lo, hi);
    lo = -lo;
    hi = -hi;
  }
  axis.direction = d;
  axis.point = p0 + lo * d;
  axis.height = height;
  axis.symmetry_score = symmetry_score(mesh, axis.point, d, height, options);
  return axis;
}

namespace {

/// Separating-axis test of the unit pixel [x, x+1] × [y, y+1] against a 2-D triangle.
bool pixel_overlaps(double x, double y, const std::array<Eigen::Vector2d, 3>& t) {
  const Eigen::Vector2d box[4] = {{x, y}, {x + 1, y}, {x + 1, y + 1}, {x, y + 1}};
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector2d edge = t[(e + 1) % 3] - t[e];
    const Eigen::Vector2d n(-edge.y(), edge.x());
    if (n.squaredNorm() == 0) continue;
    double tmin = INFINITY, tmax = -INFINITY, bmin = INFINITY, bmax = -INFINITY;
    for (const auto& p : t) tmin = std::min(tmin, n.dot(p)), tmax = std::max(tmax, n.dot(p));
    for (const auto& p : box) bmin = std::min(bmin, n.dot(p)), bmax = std::max(bmax, n.dot(p));
    if (tmax < bmin || bmax < tmin) return false;
  }
  return true;  // the box axes are covered by the bounding-box loop of the caller
}

/// The (height, radius) half-plane as a pixel raster: height along x (from hmin, `pad` pixels
/// of margin), radius along y from the axis, square pixels of side `px`.
struct HalfPlaneRaster {
  Vec3 point, direction;  // the axis
  double hmin = 0, px = 1;
  int pad = 0, width = 0, rows = 0;
  std::vector<std::uint8_t> occupied;

  Eigen::Vector2d pixel_of(const Vec3& p) const {
    const Vec3 q = p - point;
    const double h = q.dot(direction);
    return {(h - hmin) / px + pad, (q - h * direction).norm() / px};
  }
  std::uint8_t& at(int x, int y) { return occupied[static_cast<std::size_t>(y) * width + x]; }

  /// Marks every pixel the 2-D triangle overlaps (conservative).
  void fill(const std::array<Eigen::Vector2d, 3>& t) {
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].x(), t[1].x(), t[2].x()}))));
    const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({t[0].x(), t[1].x(), t[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].y(), t[1].y(), t[2].y()}))));
    const int y1 = std::min(rows - 1, static_cast<int>(std::floor(std::max({t[0].y(), t[1].y(), t[2].y()}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (!at(x, y) && pixel_overlaps(x, y, t)) at(x, y) = 1;
      }
    }
  }

  /// Marks the image of a 3-D triangle. The map to (height, radius) is not linear — the radius
  /// is the distance to the axis, convex along the triangle — so the image of a wide facet
  /// around the axis, or of a cap without a centre vertex, reaches radii well inside its
  /// vertices' images. A triangle whose edge midpoints or centroid lie more than half a pixel
  /// from the 2-D triangle of its vertices' images is split at its edge midpoints (at most
  /// `depth` times) until each piece is that close.
  void fill(const Vec3& a, const Vec3& b, const Vec3& c, int depth) {
    const std::array<Eigen::Vector2d, 3> t = {pixel_of(a), pixel_of(b), pixel_of(c)};
    const Vec3 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
    const double deviation = std::max({std::abs(pixel_of(ab).y() - 0.5 * (t[0].y() + t[1].y())),
                                       std::abs(pixel_of(bc).y() - 0.5 * (t[1].y() + t[2].y())),
                                       std::abs(pixel_of(ca).y() - 0.5 * (t[2].y() + t[0].y())),
                                       std::abs(pixel_of((a + b + c) / 3.0).y() - (t[0].y() + t[1].y() + t[2].y()) / 3.0)});
    if (depth == 0 || !(deviation > 0.5)) return fill(t);
    fill(a, ab, ca, depth - 1);
    fill(ab, b, bc, depth - 1);
    fill(ca, bc, c, depth - 1);
    fill(ab, bc, ca, depth - 1);
  }
};

/// Splits of one triangle that outline_curve allows (4^12 pieces at most; a piece is then a
/// few pixels even for a cap as wide as the piece is tall at raster 16384).
constexpr int kMaxSplitDepth = 12;

}  // namespace

Result<Curve> outline_curve(const Mesh& mesh, const SymmetryAxis& axis, const OutlineOptions& options) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  if (options.samples < 2 || options.raster < 16 || options.raster > 16384) {
    return Status(ErrorCode::kInvalidArgument, "outline: samples must be ≥ 2 and raster within 16…16384");
  }
  const Vec3 d = axis.direction.normalized();
  double hmin = INFINITY, hmax = -INFINITY, rmax = 0;
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3 q = mesh.positions.row(v).transpose() - axis.point;
    const double h = q.dot(d);
    hmin = std::min(hmin, h);
    hmax = std::max(hmax, h);
    rmax = std::max(rmax, (q - h * d).norm());
  }
  const double H = hmax - hmin;
  if (!(H > 1e-9 * rmax)) return Status(ErrorCode::kDegenerateInput, "outline: no height along the axis (a flat piece)");
  HalfPlaneRaster raster;
  raster.point = axis.point;
  raster.direction = d;
  raster.hmin = hmin;
  raster.px = H / options.raster;
  raster.pad = 3;
  raster.width = options.raster + 2 * raster.pad + 1;
  const double px = raster.px;
  const int pad = raster.pad, W = raster.width;
  // Sized in floating point first: a very flat piece would overflow an int here.
  const double rows = std::ceil(rmax / px) + pad + 1;
  if (!(static_cast<double>(W) * rows <= 64e6)) return Status(ErrorCode::kLimitExceeded, "outline: raster too large (wide, flat piece?)");
  const int R = raster.rows = static_cast<int>(rows);
  raster.occupied.assign(static_cast<std::size_t>(W) * R, 0);
  std::vector<std::uint8_t>& occ = raster.occupied;
  auto at = [&](int x, int y) -> std::uint8_t& { return raster.at(x, y); };
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    raster.fill(mesh.positions.row(mesh.triangles(f, 0)).transpose(), mesh.positions.row(mesh.triangles(f, 1)).transpose(),
                mesh.positions.row(mesh.triangles(f, 2)).transpose(), kMaxSplitDepth);
  }
  // The axis segment, and the end columns from the axis to the outermost pixel (closing a
  // base or top that the scan missed).
  const int xa = pad, xb = pad + options.raster - 1;
  for (int x = xa; x <= xb; ++x) at(x, 0) = 1;
  for (int x : {xa, xb}) {
    int top = 0;
    for (int y = 0; y < R; ++y) {
      if (at(x, y)) top = y;
    }
    for (int y = 0; y <= top; ++y) at(x, y) = 1;
  }
  // Moore-neighbour tracing from the bottom axis pixel, outside on the left, to the top one.
  // Neighbour order: clockwise in a y-up frame, starting from the left.
  static constexpr int kDx[8] = {-1, -1, 0, 1, 1, 1, 0, -1};
  static constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};
  auto occupied = [&](int x, int y) { return x >= 0 && y >= 0 && x < W && y < R && at(x, y); };
  int sx = 0;
  while (sx < W && !occupied(sx, 0)) ++sx;
  int ex = W - 1;
  while (ex >= 0 && !occupied(ex, 0)) --ex;
  if (sx >= ex) return Status(ErrorCode::kDegenerateInput, "outline: nothing to trace");
  std::vector<Eigen::Vector2i> chain{{sx, 0}};
  int cx = sx, cy = 0, back = 0;  // back: direction index of the outside neighbour we came from
  const std::size_t max_steps = 4 * occ.size();
  while (!(cx == ex && cy == 0)) {
    int k = 0;
    for (; k < 8; ++k) {
      const int dir = (back + 1 + k) % 8;
      if (occupied(cx + kDx[dir], cy + kDy[dir])) {
        // The new backtrack: the neighbour checked just before, seen from the new pixel.
        const int prev = (back + k) % 8;
        const int px_prev = cx + kDx[prev], py_prev = cy + kDy[prev];
        cx += kDx[dir];
        cy += kDy[dir];
        for (int b = 0; b < 8; ++b) {
          if (cx + kDx[b] == px_prev && cy + kDy[b] == py_prev) back = b;
        }
        break;
      }
    }
    if (k == 8 || chain.size() > max_steps) return Status(ErrorCode::kInternal, "outline: boundary trace did not close");
    chain.emplace_back(cx, cy);
  }
  // Pixel centres to (radius, height); smooth (ends fixed on the axis); resample; unit height.
  Curve pts(static_cast<Eigen::Index>(chain.size()), 2);
  for (std::size_t i = 0; i < chain.size(); ++i) {
    pts(static_cast<Eigen::Index>(i), 0) = chain[i].y() == 0 ? 0.0 : (chain[i].y() + 0.5) * px;
    pts(static_cast<Eigen::Index>(i), 1) = (chain[i].x() - pad + 0.5) * px;
  }
  if (options.smoothing > 0 && pts.rows() > 4) {
    const int half = static_cast<int>(std::ceil(3 * options.smoothing));
    Curve smooth = pts;
    for (Eigen::Index i = 1; i + 1 < pts.rows(); ++i) {
      Eigen::RowVector2d sum = Eigen::RowVector2d::Zero();
      double wsum = 0;
      for (int k = -half; k <= half; ++k) {
        const Eigen::Index j = std::clamp<Eigen::Index>(i + k, 0, pts.rows() - 1);
        const double w = std::exp(-0.5 * k * k / (options.smoothing * options.smoothing));
        sum += w * pts.row(j);
        wsum += w;
      }
      smooth.row(i) = sum / wsum;
    }
    pts = smooth;
  }
  Curve curve = resample_by_arc_length(pts, options.samples);
  const double h0 = curve(0, 1), h1 = curve(curve.rows() - 1, 1);
  if (!(h1 > h0)) return Status(ErrorCode::kDegenerateInput, "outline: traced curve has no height");
  curve.col(1) = (curve.col(1).array() - h0) / (h1 - h0);
  curve.col(0) /= (h1 - h0);
  curve(0, 0) = 0;
  curve(curve.rows() - 1, 0) = 0;
  return curve;
}

Result<Outline> outline(const Mesh& mesh, const OutlineOptions& options) {
  TS_ASSIGN_OR_RETURN(SymmetryAxis axis, symmetry_axis(mesh, options.axis));
  TS_ASSIGN_OR_RETURN(Curve curve, outline_curve(mesh, axis, options));
  return Outline{axis, std::move(curve)};
}

Result<Curve> unit_width_curve(const Curve& outline) {
  if (outline.cols() != 2 || outline.rows() < 2) return Status(ErrorCode::kInvalidArgument, "unit_width_curve: not a (radius, height) curve");
  const double width = outline.col(0).maxCoeff();
  if (!(width > 0) || !std::isfinite(width)) return Status(ErrorCode::kDegenerateInput, "unit_width_curve: the outline has no width");
  return Curve(outline / width);
}

}  // namespace turnstyle
