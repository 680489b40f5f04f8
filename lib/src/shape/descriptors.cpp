#include "turnstyle/shape/descriptors.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <thread>

#include "turnstyle/base/checksum.h"
#include "turnstyle/base/parallel.h"
#include "turnstyle/base/random.h"
#include "turnstyle/mesh/normalize.h"
#include "turnstyle/mesh/sampling.h"
#include "turnstyle/shape/local_shape.h"
#include "turnstyle/shape/slippage.h"

namespace turnstyle {
namespace {

constexpr int kPerRadius = 5;  // curvature min, max, covariance ×3
constexpr int kSlippageBase = kPerRadius * static_cast<int>(kDescriptorRadii.size());
constexpr int kPerSlippage = 12;

std::string radius_tag(int ri) {
  static const char* tags[] = {"0.01", "0.04", "0.16", "0.64"};
  return std::string("@") + tags[ri];
}

}  // namespace

std::string descriptor_name(int i) {
  if (i == kD2Descriptor) return "d2";
  if (i < 0 || i > kD2Descriptor) return "unknown";
  if (i < kSlippageBase) {
    static const char* names[] = {"curvature_min", "curvature_max", "covariance_eig0", "covariance_eig1", "covariance_eig2"};
    return names[i % kPerRadius] + radius_tag(i / kPerRadius);
  }
  const int j = i - kSlippageBase;
  const int k = j % kPerSlippage;
  return (k < 6 ? "slippage_eig" + std::to_string(k) : "slippage_tshare" + std::to_string(k - 6)) + radius_tag(j / kPerSlippage);
}

std::pair<double, double> descriptor_range(int i) {
  if (i == kD2Descriptor) return {0.0, 2.0};
  if (i < kSlippageBase) return (i % kPerRadius) < 2 ? std::pair{-2.0, 2.0} : std::pair{0.0, 0.5};
  return {0.0, 1.0};
}

LocalDescriptors local_descriptors(const SurfaceNeighborhoods& neighborhoods, const Eigen::Vector3d& base,
                                   double bounding_radius, std::uint64_t salt, std::array<bool, kDescriptorRadii.size()>* unresolved) {
  LocalDescriptors d = LocalDescriptors::Constant(NAN);
  for (std::size_t ri = 0; ri < kDescriptorRadii.size(); ++ri) {
    // The ball measured: the one asked for, or the smallest 1.25^k larger that the mesh resolves.
    const double nominal = kDescriptorRadii[ri] * bounding_radius;
    double r = nominal;
    bool resolved = neighborhoods.resolves(base, r, kMinPatchVertices);
    if (unresolved != nullptr) (*unresolved)[ri] = !resolved;
    for (; !resolved && r < kDescriptorRadii.back() * bounding_radius; resolved = neighborhoods.resolves(base, r, kMinPatchVertices)) r *= 1.25;
    if (!resolved) continue;
    const Patch patch = neighborhoods.patch(base, r, salt * 8 + ri);
    const int o = static_cast<int>(ri) * kPerRadius;
    const Curvatures k = fit_curvatures(patch, base);
    if (k.ok) {
      d(o) = std::clamp(k.min * nominal, -2.0, 2.0);
      d(o + 1) = std::clamp(k.max * nominal, -2.0, 2.0);
    }
    if (patch.points.rows() >= 3) d.segment<3>(o + 2) = covariance_eigenvalues(patch, r);
    if (static_cast<int>(ri) < kSlippageRadii) {
      const Slippage s = slippage(patch, r);
      if (s.ok) {
        const int so = kSlippageBase + static_cast<int>(ri) * kPerSlippage;
        d.segment<6>(so) = s.eigenvalues;
        d.segment<6>(so + 6) = s.translational_share;
      }
    }
  }
  return d;
}

Eigen::VectorXd soft_histogram(std::span<const double> values, double lo, double hi, int bins, double sigma_bins) {
  Eigen::VectorXd h = Eigen::VectorXd::Zero(bins);
  if (bins < 1 || !(hi > lo)) return h;
  const double width = (hi - lo) / bins;
  const double sigma = std::max(sigma_bins, 1e-6) * width;
  const int reach = static_cast<int>(std::ceil(4 * std::max(sigma_bins, 1e-6))) + 1;
  double total = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    v = std::clamp(v, lo, hi);
    const int centre = std::clamp(static_cast<int>((v - lo) / width), 0, bins - 1);
    auto cdf = [&](double x) { return 0.5 * std::erfc(-(x - v) / (sigma * std::sqrt(2.0))); };
    // End bins also take the tails beyond the range; a bin's upper edge is the next one's lower.
    const int first = std::max(0, centre - reach);
    double a = first == 0 ? 0.0 : cdf(lo + first * width);
    for (int b = first; b <= std::min(bins - 1, centre + reach); ++b) {
      const double c = b == bins - 1 ? 1.0 : cdf(lo + (b + 1) * width);
      h(b) += c - a;
      a = c;
    }
    total += 1;
  }
  if (total > 0) h /= h.sum();
  return h;
}

Eigen::MatrixXd round_to_histogram_grid(const Eigen::MatrixXd& histograms) {
  return histograms.unaryExpr([](double v) {
    if (std::isnan(v)) return v;
    return static_cast<double>(std::lround(std::clamp(v, 0.0, 1.0) * kHistogramGrid)) / kHistogramGrid;
  });
}

bool on_histogram_grid(const Eigen::MatrixXd& histograms) {
  for (Eigen::Index i = 0; i < histograms.size(); ++i) {
    const double v = histograms.data()[i];
    if (!(v >= 0.0 && v <= 1.0) || static_cast<double>(std::lround(v * kHistogramGrid)) / kHistogramGrid != v) return false;
  }
  return true;
}

Result<DescriptorSet> compute_descriptors(const Mesh& mesh, const DescriptorOptions& options) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  if (options.base_points < 1 || options.bins < 2 || options.bins > 4096 || options.d2_pairs < 1) {
    return Status(ErrorCode::kInvalidArgument, "descriptors: need base_points ≥ 1, 2 ≤ bins ≤ 4096, d2_pairs ≥ 1");
  }
  // The bounding radius and the face table every sampling draws from, concurrently.
  double R = 0.0;
  Result<SurfaceSampler> sampler = Status(ErrorCode::kInternal, "descriptors: no face table");
  TS_RETURN_IF_ERROR(parallel_for(2, options.threads, [&](std::size_t task) {
    if (task == 0) {
      R = bounding_sphere(mesh).radius;
    } else {
      sampler = SurfaceSampler::build(mesh);
    }
    return Status();
  }));
  if (!(R > 0)) return Status(ErrorCode::kDegenerateInput, "descriptors: zero bounding-sphere radius");
  TS_RETURN_IF_ERROR(sampler.status());
  NeighborhoodOptions no = options.neighborhoods;
  no.threads = options.threads;
  TS_ASSIGN_OR_RETURN(SurfaceNeighborhoods neighborhoods, SurfaceNeighborhoods::build(mesh, *sampler, no));
  DescriptorSet set;
  set.bins = options.bins;
  set.first.resize(kDescriptorCount, options.bins);
  set.second.resize(kDescriptorCount, options.bins);
  for (int sampling = 0; sampling < 2; ++sampling) {
    const SurfaceSamples base = sampler->sample(options.base_points, options.seed + 101 * sampling);
    Eigen::MatrixXd values(kLocalDescriptors, options.base_points);
    std::atomic<int> next{0};
    std::array<std::atomic<int>, kDescriptorRadii.size()> unresolved{};
    auto worker = [&] {
      for (int p = next++; p < options.base_points; p = next++) {
        std::array<bool, kDescriptorRadii.size()> grown{};
        values.col(p) = local_descriptors(neighborhoods, base.positions.row(p).transpose(), R,
                                          static_cast<std::uint64_t>(sampling) * 1'000'003ULL + static_cast<std::uint64_t>(p), &grown);
        for (std::size_t ri = 0; ri < grown.size(); ++ri) unresolved[ri] += grown[ri];
      }
    };
    unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    for (std::size_t ri = 0; ri < unresolved.size(); ++ri) set.unresolved_share[ri] += unresolved[ri] / (2.0 * options.base_points);
    Eigen::MatrixXd& out = sampling == 0 ? set.first : set.second;
    // The local descriptors' histograms, and D2 (distances between random surface point pairs,
    // relative to the bounding radius), concurrently: each writes its own rows.
    auto local_histograms = [&] {
      std::vector<double> row(static_cast<std::size_t>(options.base_points));
      for (int k = 0; k < kLocalDescriptors; ++k) {
        for (int p = 0; p < options.base_points; ++p) row[static_cast<std::size_t>(p)] = values(k, p);
        const auto [lo, hi] = descriptor_range(k);
        out.row(k) = soft_histogram(row, lo, hi, options.bins, options.sigma_bins).transpose();
      }
    };
    auto d2_histogram = [&] {
      const SurfaceSamples pairs = sampler->sample(2 * options.d2_pairs, options.seed + 7 + 101 * sampling);
      std::vector<double> d2(static_cast<std::size_t>(options.d2_pairs));
      for (std::int64_t i = 0; i < options.d2_pairs; ++i) {
        d2[static_cast<std::size_t>(i)] = (pairs.positions.row(2 * i) - pairs.positions.row(2 * i + 1)).norm() / R;
      }
      const auto [lo, hi] = descriptor_range(kD2Descriptor);
      out.row(kD2Descriptor) = soft_histogram(d2, lo, hi, options.bins, options.sigma_bins).transpose();
    };
    TS_RETURN_IF_ERROR(parallel_for(2, options.threads, [&](std::size_t task) {
      task == 0 ? local_histograms() : d2_histogram();
      return Status();
    }));
    out = round_to_histogram_grid(out);
  }
  return set;
}

Result<Eigen::MatrixXd> measurement_error(std::span<const DescriptorSet> training) {
  if (training.empty()) return Status(ErrorCode::kInvalidArgument, "measurement error needs at least one shape");
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(kDescriptorCount, training[0].bins);
  for (const auto& s : training) {
    if (s.bins != training[0].bins || s.first.rows() != kDescriptorCount) {
      return Status(ErrorCode::kInvalidArgument, "measurement error: descriptor sets differ in layout");
    }
    e += (s.first - s.second).cwiseAbs();
  }
  return Eigen::MatrixXd(e / static_cast<double>(training.size()));
}

double descriptor_distance(const DescriptorSet& a, const DescriptorSet& b, int k, const Eigen::MatrixXd& error) {
  const Eigen::RowVectorXd diff = (0.5 * (a.first.row(k) + a.second.row(k)) - 0.5 * (b.first.row(k) + b.second.row(k))).cwiseAbs();
  if (error.rows() == 0) return diff.sum();
  return (diff - error.row(k)).cwiseMax(0.0).sum();
}

Eigen::VectorXd descriptor_distances(const DescriptorSet& a, const DescriptorSet& b, const Eigen::MatrixXd& error) {
  // Column by column, as the matrices are stored, accumulating the row sums: a library query
  // computes this once per pair, and row by row it strides through five matrices.
  Eigen::VectorXd out = Eigen::VectorXd::Zero(a.first.rows());
  for (Eigen::Index c = 0; c < a.first.cols(); ++c) {
    const auto diff = (0.5 * (a.first.col(c) + a.second.col(c)) - 0.5 * (b.first.col(c) + b.second.col(c))).cwiseAbs();
    if (error.rows() == 0) {
      out += diff;
    } else {
      out += (diff - error.col(c)).cwiseMax(0.0);
    }
  }
  return out;
}

Result<Eigen::VectorXd> shape_dna(const Eigenbasis& basis, double area, int count) {
  if (count < 1 || !(area > 0)) return Status(ErrorCode::kInvalidArgument, "ShapeDNA needs count ≥ 1 and a positive area");
  if (basis.values.size() - basis.zero_modes < count) {
    return Status(ErrorCode::kInvalidArgument, "ShapeDNA: the basis has " + std::to_string(basis.values.size() - basis.zero_modes) +
                                                   " non-zero eigenvalues, " + std::to_string(count) + " wanted");
  }
  return Eigen::VectorXd(basis.values.segment(basis.zero_modes, count) * area / (4.0 * M_PI));
}

double shape_dna_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double d = 0;
  for (Eigen::Index i = 0; i < std::min(a.size(), b.size()); ++i) d += std::abs(a(i) - b(i)) / static_cast<double>(i + 1);
  return d;
}

namespace {
constexpr char kMagic[4] = {'T', 'S', 'D', 'S'};

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) | (static_cast<std::uint32_t>(p[2]) << 16) |
         (static_cast<std::uint32_t>(p[3]) << 24);
}
}  // namespace

std::vector<std::uint8_t> serialize(const DescriptorSet& set) {
  std::vector<std::uint8_t> out(kMagic, kMagic + 4);
  put_u32(out, DescriptorSet::kVersion);
  put_u32(out, static_cast<std::uint32_t>(set.bins));
  put_u32(out, static_cast<std::uint32_t>(set.first.rows()));
  for (const Eigen::MatrixXd* m : {&set.first, &set.second}) {
    for (Eigen::Index r = 0; r < m->rows(); ++r) {
      for (Eigen::Index c = 0; c < m->cols(); ++c) {
        const auto bits = std::bit_cast<std::uint64_t>((*m)(r, c));
        put_u32(out, static_cast<std::uint32_t>(bits));
        put_u32(out, static_cast<std::uint32_t>(bits >> 32));
      }
    }
  }
  put_u32(out, crc32c(out));
  return out;
}

Result<DescriptorSet> deserialize_descriptor_set(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 20) return Status(ErrorCode::kParseError, "descriptor set: truncated header");
  if (std::memcmp(bytes.data(), kMagic, 4) != 0) return Status(ErrorCode::kParseError, "descriptor set: bad magic");
  const std::uint32_t version = get_u32(bytes.data() + 4), bins = get_u32(bytes.data() + 8), rows = get_u32(bytes.data() + 12);
  if (version != DescriptorSet::kVersion) {
    // Histograms of another version were sampled differently: comparing them with this
    // build's would be a silent wrong distance, so they are computed again instead.
    return Status(ErrorCode::kUnsupported, "descriptor set: version " + std::to_string(version) + " (this build reads " +
                                               std::to_string(DescriptorSet::kVersion) + "; compute the features again)");
  }
  if (rows != kDescriptorCount || bins < 2 || bins > 4096) return Status(ErrorCode::kParseError, "descriptor set: bad layout");
  const std::size_t expected = 16 + 2 * static_cast<std::size_t>(rows) * bins * 8 + 4;
  if (bytes.size() != expected) {
    return Status(ErrorCode::kParseError, "descriptor set: " + std::to_string(bytes.size()) + " bytes, expected " +
                                              std::to_string(expected));
  }
  if (crc32c(bytes.first(expected - 4)) != get_u32(bytes.data() + expected - 4)) {
    return Status(ErrorCode::kCorrupted, "descriptor set: checksum mismatch");
  }
  DescriptorSet set;
  set.bins = static_cast<int>(bins);
  set.first.resize(rows, bins);
  set.second.resize(rows, bins);
  const std::uint8_t* p = bytes.data() + 16;
  for (Eigen::MatrixXd* m : {&set.first, &set.second}) {
    for (Eigen::Index r = 0; r < m->rows(); ++r) {
      for (Eigen::Index c = 0; c < m->cols(); ++c, p += 8) {
        const std::uint64_t bits = get_u32(p) | (static_cast<std::uint64_t>(get_u32(p + 4)) << 32);
        (*m)(r, c) = std::bit_cast<double>(bits);
      }
    }
  }
  if (!set.first.allFinite() || !set.second.allFinite()) return Status(ErrorCode::kCorrupted, "descriptor set: non-finite values");
  return set;
}

}  // namespace turnstyle
