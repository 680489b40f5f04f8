#include "turnstyle/io/compact_features.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <string>

#include "turnstyle/shape/descriptors.h"

namespace turnstyle::io {
namespace {

constexpr std::int64_t kGrid = kHistogramGrid;

std::uint32_t zigzag(std::int64_t v) { return static_cast<std::uint32_t>(v >= 0 ? 2 * v : -2 * v - 1); }
std::int64_t unzigzag(std::uint32_t u) { return (u & 1) ? -static_cast<std::int64_t>(u >> 1) - 1 : static_cast<std::int64_t>(u >> 1); }

// Each histogram row's residuals in a Rice code (Golomb with a power of two): the value's high
// part in unary (that many 0 bits, then a 1), its low `shift` bits as they are, least significant
// bit first. The residuals of a smooth histogram are near-geometric, which a Rice code with the
// best shift per row suits: measured against Draco's rANS coder, smaller on real crowns (whose
// zero tails cost nothing here), 3 % larger on synthesized histograms, and twice as fast to
// decode — which every scan pays for each shape it reads (docs/library.md).
constexpr int kMaxShift = 31;
constexpr std::uint32_t kEscape = 32;  ///< a high part this large: 32 zero bits, then the value in 32 bits

class BitWriter {
 public:
  explicit BitWriter(ByteWriter& out) : out_(out) {}
  void put(std::uint64_t value, int bits) {  // bits ≤ 32
    acc_ |= (value & ((std::uint64_t{1} << bits) - 1)) << used_;
    used_ += bits;
    while (used_ >= 8) out_.u8(static_cast<std::uint8_t>(acc_)), acc_ >>= 8, used_ -= 8;
  }
  void rice(std::uint32_t value, int shift) {
    const std::uint32_t high = value >> shift;
    if (high >= kEscape) {
      put(0, 32), put(value, 32);
      return;
    }
    put(std::uint64_t{1} << high, static_cast<int>(high) + 1);
    put(value, shift);
  }
  void finish() {
    if (used_ > 0) out_.u8(static_cast<std::uint8_t>(acc_));
    acc_ = 0, used_ = 0;
  }

 private:
  ByteWriter& out_;
  std::uint64_t acc_ = 0;
  int used_ = 0;
};

class BitReader {
 public:
  explicit BitReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::uint32_t get(int bits) {  // bits ≤ 32
    fill();
    if (bits > held_) return overrun_ = true, 0;
    const auto v = static_cast<std::uint32_t>(window_ & ((std::uint64_t{1} << bits) - 1));
    window_ >>= bits, held_ -= bits;
    return v;
  }
  std::uint32_t rice(int shift) {
    fill();
    const int zeros = window_ == 0 ? 64 : std::countr_zero(window_);
    if (zeros >= static_cast<int>(kEscape)) {
      (void)get(32);
      return get(32);
    }
    if (zeros + 1 > held_) return overrun_ = true, 0;
    const int length = zeros + 1 + shift;
    if (length <= held_) {  // the whole code in the window: one shift and one mask
      const auto low = static_cast<std::uint32_t>((window_ >> (zeros + 1)) & ((std::uint64_t{1} << shift) - 1));
      window_ = length == 64 ? 0 : window_ >> length, held_ -= length;
      return (static_cast<std::uint32_t>(zeros) << shift) | low;
    }
    window_ >>= zeros + 1, held_ -= zeros + 1;
    return (static_cast<std::uint32_t>(zeros) << shift) | get(shift);
  }
  /// False when a read went past the last byte.
  bool ok() const { return !overrun_; }

 private:
  void fill() {
    if (held_ > 56) return;
    if (position_ + 8 <= bytes_.size()) {  // eight bytes at once, as many of them taken as fit
      std::uint64_t next = 0;
      for (int i = 0; i < 8; ++i) next |= static_cast<std::uint64_t>(bytes_[position_ + static_cast<std::size_t>(i)]) << (8 * i);
      const int taken = (63 - held_) / 8;
      window_ |= next << held_;
      position_ += static_cast<std::size_t>(taken), held_ += 8 * taken;
      return;
    }
    while (held_ <= 56 && position_ < bytes_.size()) window_ |= static_cast<std::uint64_t>(bytes_[position_++]) << held_, held_ += 8;
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t position_ = 0;
  std::uint64_t window_ = 0;
  int held_ = 0;
  bool overrun_ = false;
};

/// The shift that codes `values` in the fewest bits.
int best_shift(std::span<const std::uint32_t> values) {
  int best = 0;
  std::uint64_t best_bits = ~std::uint64_t{0};
  for (int shift = 0; shift <= kMaxShift; ++shift) {
    std::uint64_t bits = 0;
    for (std::uint32_t v : values) bits += (v >> shift) >= kEscape ? 64 : (v >> shift) + 1 + static_cast<std::uint64_t>(shift);
    if (bits < best_bits) best = shift, best_bits = bits;
  }
  return best;
}

/// The histograms' codes, descriptor by descriptor (row by row). A row's bins outside
/// [first, first + count) are zero in both samplings; within, per bin, the sum of the two
/// samplings' grid integers as its difference from the previous bin's sum (the histograms are
/// smooth), and the samplings' difference (their noise), both zigzagged. The row's codes: first
/// and count (each in the bits that hold `bins`), the two shifts (5 bits each), the sums' Rice
/// codes, the differences'.
void write_histogram_codes(ByteWriter& w, const DescriptorSet& set) {
  const int bins = set.bins, width = std::bit_width(static_cast<unsigned>(bins));
  ByteWriter codes;
  BitWriter bits(codes);
  std::vector<std::int64_t> a(static_cast<std::size_t>(bins)), c(static_cast<std::size_t>(bins));
  std::vector<std::uint32_t> sums, differences;
  for (Eigen::Index k = 0; k < set.first.rows(); ++k) {
    int first = bins, last = -1;
    for (int b = 0; b < bins; ++b) {
      a[static_cast<std::size_t>(b)] = std::lround(set.first(k, b) * kGrid), c[static_cast<std::size_t>(b)] = std::lround(set.second(k, b) * kGrid);
      if (a[static_cast<std::size_t>(b)] != 0 || c[static_cast<std::size_t>(b)] != 0) first = std::min(first, b), last = b;
    }
    if (last < 0) first = 0;
    sums.clear(), differences.clear();
    std::int64_t previous = 0;
    for (int b = first; b <= last; ++b) {
      const std::int64_t sum = a[static_cast<std::size_t>(b)] + c[static_cast<std::size_t>(b)];
      sums.push_back(zigzag(sum - previous)), differences.push_back(zigzag(a[static_cast<std::size_t>(b)] - c[static_cast<std::size_t>(b)]));
      previous = sum;
    }
    const int sum_shift = best_shift(sums), difference_shift = best_shift(differences);
    bits.put(static_cast<std::uint32_t>(first), width), bits.put(sums.size(), width);
    bits.put(static_cast<std::uint32_t>(sum_shift), 5), bits.put(static_cast<std::uint32_t>(difference_shift), 5);
    for (std::uint32_t v : sums) bits.rice(v, sum_shift);
    for (std::uint32_t v : differences) bits.rice(v, difference_shift);
  }
  bits.finish();
  w.u32(static_cast<std::uint32_t>(codes.bytes().size()));
  w.raw(codes.bytes());
}

/// The histograms of write_histogram_codes; kCorrupted for codes that end early, a range past
/// the row, or a value off the grid or outside [0, 1].
Result<DescriptorSet> read_histogram_codes(ByteReader& r, int bins) {
  TS_ASSIGN_OR_RETURN(std::uint32_t length, r.u32("histogram codes"));
  TS_ASSIGN_OR_RETURN(std::span<const std::uint8_t> bytes, r.raw("histogram codes", length));
  const int width = std::bit_width(static_cast<unsigned>(bins));
  const Status off_grid(ErrorCode::kCorrupted, "compact feature blob: a histogram value off the grid");
  BitReader bits(bytes);
  // Row by row into row-major matrices (the codes' order), copied to the set's layout at the end.
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Rows first_rows = Rows::Zero(kDescriptorCount, bins), second_rows = Rows::Zero(kDescriptorCount, bins);
  std::vector<std::int64_t> sums(static_cast<std::size_t>(bins));
  for (int k = 0; k < kDescriptorCount; ++k) {
    const int first = static_cast<int>(bits.get(width)), count = static_cast<int>(bits.get(width));
    const int sum_shift = static_cast<int>(bits.get(5)), difference_shift = static_cast<int>(bits.get(5));
    if (!bits.ok()) break;
    if (first + count > bins) return Status(ErrorCode::kCorrupted, "compact feature blob: a histogram range past its bins");
    std::int64_t sum = 0;
    for (int i = 0; i < count; ++i) sums[static_cast<std::size_t>(i)] = sum += unzigzag(bits.rice(sum_shift));
    for (int i = 0; i < count; ++i) {
      const std::int64_t s = sums[static_cast<std::size_t>(i)], difference = unzigzag(bits.rice(difference_shift));
      const std::int64_t twice_a = s + difference, twice_c = s - difference;  // twice each sampling's value
      if ((twice_a & 1) || twice_a < 0 || twice_c < 0 || twice_a > 2 * kGrid || twice_c > 2 * kGrid) return off_grid;
      first_rows(k, first + i) = static_cast<double>(twice_a / 2) / kGrid;
      second_rows(k, first + i) = static_cast<double>(twice_c / 2) / kGrid;
    }
  }
  if (!bits.ok()) return Status(ErrorCode::kCorrupted, "compact feature blob: the histogram codes end early");
  DescriptorSet set;
  set.bins = bins;
  set.first = first_rows;
  set.second = second_rows;
  return set;
}

}  // namespace

Result<std::vector<std::uint8_t>> encode_compact_features(const ShapeFeatures& features, const FeatureOptions& options) {
  const DescriptorSet* set = features.descriptors ? &*features.descriptors : nullptr;
  if (set && (set->first.rows() != kDescriptorCount || set->first.cols() != options.descriptor_bins ||
              set->second.rows() != set->first.rows() || set->second.cols() != set->first.cols())) {
    return Status(ErrorCode::kInvalidArgument, "compact feature blob: histograms of the wrong shape for the options");
  }
  if (set && !(on_histogram_grid(set->first) && on_histogram_grid(set->second))) {
    return Status(ErrorCode::kInvalidArgument, "compact feature blob: histograms off the histogram grid");
  }
  ByteWriter w;
  write_format_header(w, kCompactFeatureFormat, options);
  ShapeFeatures rest = features;  // the feature blob's body, its histograms apart
  rest.descriptors.reset();
  write_shape_features(w, rest);
  w.u32(set ? 1 : 0);
  if (set) write_histogram_codes(w, *set);
  w.crc();
  return w.take();
}

Result<FeatureBlob> decode_compact_features(std::span<const std::uint8_t> bytes, const Limits& limits) {
  TS_RETURN_IF_ERROR(check_limit("compact feature blob size", bytes.size(), limits.max_input_bytes));
  ByteReader r(bytes, "compact feature blob");
  FeatureBlob blob;
  TS_RETURN_IF_ERROR(read_format_header(r, kCompactFeatureFormat, blob.options).status());
  TS_ASSIGN_OR_RETURN(blob.features, read_shape_features(r, blob.options));
  if (blob.features.descriptors) return Status(ErrorCode::kParseError, "compact feature blob: histograms outside their codes");
  TS_ASSIGN_OR_RETURN(bool has_histograms, r.flag("histogram flag"));
  if (has_histograms) {
    TS_ASSIGN_OR_RETURN(DescriptorSet set, read_histogram_codes(r, blob.options.descriptor_bins));
    blob.features.descriptors = std::move(set);
  }
  TS_RETURN_IF_ERROR(r.finish());
  return blob;
}

std::vector<std::uint8_t> stored_features(const ShapeFeatures& features, const FeatureOptions& options) {
  auto compact = encode_compact_features(features, options);
  return compact.ok() ? std::move(*compact) : serialize_features(features, options);
}

Result<FeatureBlob> read_stored_features(std::span<const std::uint8_t> bytes, const Limits& limits) {
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), kCompactFeatureFormat.magic, 4) == 0) return decode_compact_features(bytes, limits);
  return deserialize_features(bytes, limits);
}

}  // namespace turnstyle::io
