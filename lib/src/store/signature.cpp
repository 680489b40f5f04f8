#include "turnstyle/store/signature.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "turnstyle/base/bytes.h"
#include "turnstyle/base/random.h"
#include "turnstyle/shape/descriptors.h"
#include "turnstyle/shape/outline.h"

namespace turnstyle {
namespace {

constexpr int kCurveSamples = 16;        ///< points of an outline block
constexpr std::size_t kMaxLists = 4096;
constexpr std::size_t kPerListSample = 64;  ///< k-means reads at most this many codes per list
constexpr Eigen::Index kExactCovariance = 512;  ///< embeddings up to this length: the covariance's eigenvectors
constexpr Eigen::Index kOversample = 16;       ///< of the randomized range finder
constexpr int kPowerIterations = 3;
constexpr Eigen::Index kBlockRows = 1024;      ///< points per product in nearest_lists
constexpr std::size_t kMaxDimensions = 1024;   ///< a stored space's signature length, at most

/// `curve` at kCurveSamples evenly spaced rows, flattened (x, y) and scaled by `w / samples`.
void append_curve(const Curve& curve, double w, std::vector<double>& out) {
  const Eigen::Index rows = curve.rows();
  for (int i = 0; i < kCurveSamples; ++i) {
    const Eigen::Index r = rows <= 1 ? 0 : static_cast<Eigen::Index>(std::lround(static_cast<double>(i) * static_cast<double>(rows - 1) / (kCurveSamples - 1)));
    for (Eigen::Index c = 0; c < curve.cols(); ++c) out.push_back(w * curve(r, c) / kCurveSamples);
  }
}

}  // namespace

Result<Eigen::VectorXd> signature_embedding(const Model& metric, const ShapeFeatures& f) {
  const Eigen::VectorXd& w = metric.weights.weight;
  if (w.size() != static_cast<Eigen::Index>(metric.metric_names.size())) {
    return Status(ErrorCode::kInvalidArgument, "signature: the metric has " + std::to_string(w.size()) + " weights for " +
                                                   std::to_string(metric.metric_names.size()) + " metrics");
  }
  std::vector<double> out;
  int k = 0;  // the next descriptor: their metrics come in descriptor order
  for (std::size_t m = 0; m < metric.metric_names.size(); ++m) {
    const std::string& name = metric.metric_names[m];
    const double wm = w(static_cast<Eigen::Index>(m));
    if (name == "outline_ctiw" || name == "outline_ctiw_width") {
      if (!f.outline || f.outline->rows() < 2) return Status(ErrorCode::kInvalidArgument, "signature: no outline curve");
      if (name == "outline_ctiw") {
        append_curve(*f.outline, wm, out);
      } else {
        TS_ASSIGN_OR_RETURN(const Curve wide, unit_width_curve(*f.outline));
        append_curve(wide, wm, out);
      }
    } else if (name == "shape_dna") {
      if (!f.shape_dna) return Status(ErrorCode::kInvalidArgument, "signature: no ShapeDNA");
      for (Eigen::Index i = 0; i < f.shape_dna->size(); ++i) out.push_back(wm * (*f.shape_dna)(i) / static_cast<double>(i + 1));
    } else if (name == "adf_signature") {
      if (!f.adf_signature || f.adf_signature->size() == 0) return Status(ErrorCode::kInvalidArgument, "signature: no ADF signature");
      const double n = static_cast<double>(f.adf_signature->size());
      for (Eigen::Index i = 0; i < f.adf_signature->size(); ++i) out.push_back(wm * (*f.adf_signature)(i) / n);
    } else {
      if (k >= kDescriptorCount || name != descriptor_name(k)) return Status(ErrorCode::kInvalidArgument, "signature: no embedding for metric '" + name + "'");
      if (!f.descriptors || f.descriptors->first.rows() != kDescriptorCount) {
        return Status(ErrorCode::kInvalidArgument, "signature: no descriptor histograms");
      }
      const DescriptorSet& d = *f.descriptors;
      for (Eigen::Index b = 0; b < d.first.cols(); ++b) out.push_back(wm * 0.5 * (d.first(k, b) + d.second(k, b)));
      ++k;
    }
  }
  for (double v : out) {
    if (!std::isfinite(v)) return Status(ErrorCode::kInvalidArgument, "signature: the features hold a value that is not finite");
  }
  return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size())));
}

Result<SignatureSpace> principal_space(const Eigen::MatrixXd& sample, const SignatureOptions& options) {
  const Eigen::Index n = sample.rows(), dims = sample.cols();
  if (n < 2 || dims < 1) return Status(ErrorCode::kInvalidArgument, "signature: learning needs two embeddings (" + std::to_string(n) + " given)");
  if (options.dimensions < 1 || static_cast<std::size_t>(options.dimensions) > kMaxDimensions) {
    return Status(ErrorCode::kInvalidArgument, "signature: 1 to " + std::to_string(kMaxDimensions) + " dimensions");
  }
  SignatureSpace out;
  out.probes = std::max<std::size_t>(options.probes, 1);
  out.mean = sample.colwise().mean().transpose();
  const Eigen::MatrixXd centred = sample.rowwise() - out.mean.transpose();
  const Eigen::Index keep = std::min<Eigen::Index>({options.dimensions, dims, n - 1});
  // The leading principal directions: from the covariance when E is short, else by a randomized
  // range finder with power iterations (Halko, Martinsson & Tropp 2011, alg. 4.4) on the sample.
  Eigen::MatrixXd directions(dims, keep);
  if (dims <= kExactCovariance) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(centred.transpose() * centred);
    if (eig.info() != Eigen::Success) return Status(ErrorCode::kNumericalFailure, "signature: the covariance eigensolver failed");
    directions = eig.eigenvectors().rightCols(keep).rowwise().reverse();
  } else {
    const Eigen::Index width = std::min<Eigen::Index>(keep + kOversample, std::min(dims, n));
    Rng rng(options.seed);
    Eigen::MatrixXd omega(dims, width);
    for (Eigen::Index j = 0; j < width; ++j) {
      for (Eigen::Index i = 0; i < dims; ++i) omega(i, j) = rng.normal();
    }
    auto orthonormal = [](const Eigen::MatrixXd& a) {
      Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
      return Eigen::MatrixXd(qr.householderQ() * Eigen::MatrixXd::Identity(a.rows(), a.cols()));
    };
    Eigen::MatrixXd q = orthonormal(centred * omega);
    for (int i = 0; i < kPowerIterations; ++i) q = orthonormal(centred * orthonormal(centred.transpose() * q));
    const Eigen::MatrixXd b = q.transpose() * centred;  // width × dims
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(b * b.transpose());
    if (eig.info() != Eigen::Success) return Status(ErrorCode::kNumericalFailure, "signature: the range eigensolver failed");
    const Eigen::MatrixXd u = eig.eigenvectors().rightCols(keep).rowwise().reverse();
    directions = b.transpose() * u;
    for (Eigen::Index c = 0; c < keep; ++c) {
      const double norm = directions.col(c).norm();
      directions.col(c) = norm > 0 ? Eigen::VectorXd(directions.col(c) / norm) : Eigen::VectorXd::Zero(dims);
    }
  }
  // Orthonormal in order (a rank-deficient sample leaves trailing directions of no variance,
  // which the products above do not keep orthogonal): the leading ones' span is kept.
  {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(directions);
    Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(dims, keep);
    for (Eigen::Index c = 0; c < keep; ++c) {
      if (q.col(c).dot(directions.col(c)) < 0) q.col(c) = -q.col(c);  // the sign of the direction found
    }
    directions = std::move(q);
  }
  out.projection = directions.transpose().cast<float>();
  // One int8 step: the sample's largest |coordinate| over 127 (a zero direction gets 1).
  const Eigen::MatrixXd projected = centred * out.projection.transpose().cast<double>();
  out.step = (projected.cwiseAbs().colwise().maxCoeff().transpose() / 127.0).unaryExpr([](double s) { return s > 0 ? s : 1.0; });
  return out;
}

std::vector<SignatureCode> encode_signatures(const SignatureSpace& space, const Eigen::MatrixXd& embeddings) {
  const Eigen::MatrixXf p = (embeddings.rowwise() - space.mean.transpose()).cast<float>() * space.projection.transpose();
  std::vector<SignatureCode> out(static_cast<std::size_t>(p.rows()), SignatureCode(static_cast<std::size_t>(p.cols())));
  for (Eigen::Index r = 0; r < p.rows(); ++r) {
    for (Eigen::Index d = 0; d < p.cols(); ++d) {
      out[static_cast<std::size_t>(r)][static_cast<std::size_t>(d)] = static_cast<std::int8_t>(std::clamp(std::lround(p(r, d) / space.step(d)), -127L, 127L));
    }
  }
  return out;
}

SignatureCode encode_signature(const SignatureSpace& space, const Eigen::VectorXd& e) {
  return encode_signatures(space, Eigen::MatrixXd(e.transpose())).front();
}

Eigen::VectorXf decode_signature(const SignatureSpace& space, std::span<const std::int8_t> code) {
  Eigen::VectorXf out(static_cast<Eigen::Index>(code.size()));
  for (std::size_t d = 0; d < code.size(); ++d) out(static_cast<Eigen::Index>(d)) = static_cast<float>(code[d] * space.step(static_cast<Eigen::Index>(d)));
  return out;
}

float signature_distance(const SignatureSpace& space, const Eigen::VectorXf& query, std::span<const std::int8_t> code) {
  float sum = 0;
  const std::size_t n = std::min(code.size(), static_cast<std::size_t>(query.size()));
  for (std::size_t d = 0; d < n; ++d) {
    const float diff = query(static_cast<Eigen::Index>(d)) - static_cast<float>(code[d]) * static_cast<float>(space.step(static_cast<Eigen::Index>(d)));
    sum += diff * diff;
  }
  return sum;
}

std::vector<std::int32_t> nearest_lists(const SignatureSpace& space, const Eigen::MatrixXf& points) {
  std::vector<std::int32_t> out(static_cast<std::size_t>(points.rows()), 0);
  if (space.centroids.rows() == 0) return out;
  // ‖x − c‖² = ‖x‖² − 2 x·c + ‖c‖², the middle term one product per block of points.
  const Eigen::RowVectorXf centroid_norms = space.centroids.rowwise().squaredNorm().transpose();
  for (Eigen::Index first = 0; first < points.rows(); first += kBlockRows) {
    const Eigen::Index rows = std::min(kBlockRows, points.rows() - first);
    const Eigen::MatrixXf d =
        (-2.0f * (points.block(first, 0, rows, space.centroids.cols()) * space.centroids.transpose())).rowwise() + centroid_norms;
    for (Eigen::Index r = 0; r < rows; ++r) {
      Eigen::Index best = 0;
      d.row(r).minCoeff(&best);
      out[static_cast<std::size_t>(first + r)] = static_cast<std::int32_t>(best);
    }
  }
  return out;
}

std::int32_t nearest_list(const SignatureSpace& space, const Eigen::VectorXf& query) {
  return nearest_lists(space, Eigen::MatrixXf(query.transpose())).front();
}

std::vector<std::int32_t> probe_lists(const SignatureSpace& space, const Eigen::VectorXf& query, std::size_t probes) {
  const Eigen::VectorXf d = (space.centroids.rowwise() - query.head(space.centroids.cols()).transpose()).rowwise().squaredNorm();
  std::vector<std::int32_t> order(static_cast<std::size_t>(d.size()));
  std::iota(order.begin(), order.end(), 0);
  const std::size_t keep = std::min(probes, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(),
                    [&](std::int32_t a, std::int32_t b) { return d(a) < d(b) || (d(a) == d(b) && a < b); });
  order.resize(keep);
  return order;
}

Status fit_lists(SignatureSpace& space, std::span<const SignatureCode> codes, std::size_t lists, const SignatureOptions& options) {
  if (codes.empty()) return Status(ErrorCode::kInvalidArgument, "signature: no codes to fit lists to");
  if (lists == 0) lists = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(codes.size()))));
  lists = std::clamp<std::size_t>(lists, 1, std::min(kMaxLists, codes.size()));
  const int dims = std::clamp(options.list_dimensions, 1, space.dimensions());  // the lists live in the leading directions
  // A seeded subsample of at most kPerListSample codes per list.
  Rng rng(options.seed);
  std::vector<std::size_t> chosen(codes.size());
  std::iota(chosen.begin(), chosen.end(), std::size_t{0});
  const std::size_t take = std::min(codes.size(), lists * kPerListSample);
  for (std::size_t i = 0; i < take; ++i) std::swap(chosen[i], chosen[i + static_cast<std::size_t>(rng.below(chosen.size() - i))]);
  chosen.resize(take);
  std::sort(chosen.begin(), chosen.end());
  Eigen::MatrixXf points(static_cast<Eigen::Index>(take), dims);
  for (std::size_t i = 0; i < take; ++i) {
    if (codes[chosen[i]].size() != static_cast<std::size_t>(space.dimensions())) {
      return Status(ErrorCode::kInvalidArgument, "signature: a code of the wrong length");
    }
    points.row(static_cast<Eigen::Index>(i)) = decode_signature(space, codes[chosen[i]]).head(dims).transpose();
  }
  // k-means++ seeding, then Lloyd's iterations; an emptied list takes the point farthest from its centroid.
  Eigen::MatrixXf centroids(static_cast<Eigen::Index>(lists), dims);
  centroids.row(0) = points.row(static_cast<Eigen::Index>(rng.below(take)));
  Eigen::VectorXf nearest = (points.rowwise() - centroids.row(0)).rowwise().squaredNorm();
  for (std::size_t c = 1; c < lists; ++c) {
    const double total = nearest.cast<double>().sum();
    Eigen::Index pick = 0;
    if (total > 0) {
      double r = rng.uniform() * total;
      for (pick = 0; pick + 1 < nearest.size() && (r -= nearest(pick)) > 0; ++pick) {
      }
    } else {
      pick = static_cast<Eigen::Index>(rng.below(take));
    }
    centroids.row(static_cast<Eigen::Index>(c)) = points.row(pick);
    nearest = nearest.cwiseMin((points.rowwise() - centroids.row(static_cast<Eigen::Index>(c))).rowwise().squaredNorm());
  }
  for (int iteration = 0; iteration < options.kmeans_iterations; ++iteration) {
    space.centroids = centroids;
    const std::vector<std::int32_t> assigned = nearest_lists(space, points);
    Eigen::VectorXf distance(static_cast<Eigen::Index>(take));
    for (std::size_t i = 0; i < take; ++i) {
      distance(static_cast<Eigen::Index>(i)) = (points.row(static_cast<Eigen::Index>(i)) - centroids.row(assigned[i])).squaredNorm();
    }
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(centroids.rows(), dims);
    std::vector<std::size_t> count(lists, 0);
    for (std::size_t i = 0; i < take; ++i) {
      sums.row(assigned[i]) += points.row(static_cast<Eigen::Index>(i)).cast<double>();
      ++count[static_cast<std::size_t>(assigned[i])];
    }
    for (std::size_t c = 0; c < lists; ++c) {
      if (count[c] > 0) {
        centroids.row(static_cast<Eigen::Index>(c)) = (sums.row(static_cast<Eigen::Index>(c)) / static_cast<double>(count[c])).cast<float>();
      } else {
        Eigen::Index far = 0;
        distance.maxCoeff(&far);
        centroids.row(static_cast<Eigen::Index>(c)) = points.row(far);
        distance(far) = 0;
      }
    }
  }
  space.centroids = std::move(centroids);
  space.indexed = codes.size();
  return Status();
}

std::vector<std::uint8_t> serialize(const SignatureSpace& space) {
  ByteWriter w;
  write_format_header(w, SignatureSpace::kFormat, space.features);
  w.string(metric_set_name(space.metric_set));
  w.u32(space.metric_crc);
  w.vector(space.mean);
  w.matrix(space.projection.cast<double>());
  w.vector(space.step);
  w.matrix(space.centroids.cast<double>());
  w.u64(space.probes);
  w.u64(space.indexed);
  w.crc();
  return w.take();
}

Result<SignatureSpace> deserialize_signature_space(std::span<const std::uint8_t> bytes) {
  ByteReader r(bytes, "signature index");
  SignatureSpace s;
  TS_RETURN_IF_ERROR(read_format_header(r, SignatureSpace::kFormat, s.features).status());
  TS_ASSIGN_OR_RETURN(std::string set, r.string("metric set", 64));
  TS_ASSIGN_OR_RETURN(s.metric_set, parse_metric_set(set));
  TS_ASSIGN_OR_RETURN(s.metric_crc, r.u32("model checksum"));
  constexpr std::size_t kMaxEmbedding = 1 << 16;
  TS_ASSIGN_OR_RETURN(s.mean, r.vector("mean", kMaxEmbedding));
  TS_ASSIGN_OR_RETURN(const Eigen::MatrixXd projection, r.matrix("projection", kMaxDimensions * kMaxEmbedding));
  s.projection = projection.cast<float>();
  TS_ASSIGN_OR_RETURN(s.step, r.vector("steps", kMaxDimensions));
  TS_ASSIGN_OR_RETURN(const Eigen::MatrixXd centroids, r.matrix("centroids", kMaxLists * kMaxDimensions));
  TS_ASSIGN_OR_RETURN(std::uint64_t probes, r.u64("probes"));
  TS_ASSIGN_OR_RETURN(std::uint64_t indexed, r.u64("indexed shapes"));
  TS_RETURN_IF_ERROR(r.finish());
  if (s.projection.cols() != s.mean.size() || s.step.size() != s.projection.rows() || s.projection.rows() < 1 ||
      (centroids.size() > 0 && centroids.cols() > s.projection.rows()) || (s.step.array() <= 0).any() || !s.step.allFinite()) {
    return Status(ErrorCode::kParseError, "signature index: its parts do not fit together");
  }
  s.centroids = centroids.cast<float>();
  s.probes = static_cast<std::size_t>(std::max<std::uint64_t>(probes, 1));
  s.indexed = static_cast<std::size_t>(indexed);
  return s;
}

}  // namespace turnstyle
