// The compact feature blob a library stores (adapters/src/compact_features.cpp): computed features
// back bit for bit in under a quarter of the feature blob's size, off-grid histograms refused (and
// stored as a feature blob instead), and every damaged, truncated or crafted blob refused.
#include <bit>
#include <cstring>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/base/checksum.h"
#include "turnstyle/io/compact_features.h"
#include "turnstyle/pipeline/processor.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

void check_same(const FeatureBlob& read, const ShapeFeatures& f, FeatureOptions o) {
  o.threads = 0;  // not part of what features are
  CHECK(read.options == o);
  CHECK(read.features.symmetry_score == f.symmetry_score);
  REQUIRE(read.features.outline.has_value() == f.outline.has_value());
  if (f.outline) CHECK(*read.features.outline == *f.outline);
  REQUIRE(read.features.descriptors.has_value() == f.descriptors.has_value());
  if (f.descriptors) {
    CHECK(read.features.descriptors->bins == f.descriptors->bins);
    CHECK(read.features.descriptors->first == f.descriptors->first);  // exact: no rounding on the way
    CHECK(read.features.descriptors->second == f.descriptors->second);
  }
  REQUIRE(read.features.shape_dna.has_value() == f.shape_dna.has_value());
  if (f.shape_dna) CHECK(*read.features.shape_dna == *f.shape_dna);
  REQUIRE(read.features.adf_signature.has_value() == f.adf_signature.has_value());
  if (f.adf_signature) CHECK(*read.features.adf_signature == *f.adf_signature);
}

/// Bits least significant first, as the compact blob's histogram codes are written.
struct Bits {
  std::vector<std::uint8_t> bytes;
  int used = 0;
  void put(std::uint64_t value, int count) {
    for (int i = 0; i < count; ++i, ++used) {
      if (used % 8 == 0) bytes.push_back(0);
      bytes.back() |= static_cast<std::uint8_t>(((value >> i) & 1) << (used % 8));
    }
  }
  /// Rice code with shift 0: `value` zero bits, then a one.
  void unary(std::uint32_t value) { put(0, static_cast<int>(value)), put(1, 1); }
};

/// A compact blob of `f` whose histogram codes are these bytes, its CRC made right: what a
/// writer with a bug (or a forger) would produce.
std::vector<std::uint8_t> with_codes(const ShapeFeatures& f, const FeatureOptions& o, const std::vector<std::uint8_t>& codes) {
  ShapeFeatures rest = f;
  rest.descriptors.reset();
  // The body before the histogram flag is the blob of the features without histograms, less
  // its flag and CRC.
  std::vector<std::uint8_t> body = *io::encode_compact_features(rest, o);
  body.resize(body.size() - 8);
  ByteWriter w;
  w.raw(body);
  w.u32(1);
  w.u32(static_cast<std::uint32_t>(codes.size()));
  w.raw(codes);
  w.crc();
  return w.take();
}

/// A row's head: its range of bins [first, first + count), each in the bits that hold `bins`, and
/// shifts 0.
void row_head(Bits& bits, int bins, int first, int count) {
  const int width = std::bit_width(static_cast<unsigned>(bins));
  bits.put(static_cast<std::uint64_t>(first), width), bits.put(static_cast<std::uint64_t>(count), width), bits.put(0, 10);
}

/// Codes of every row over all bins, shifts 0: each bin's sum residual `sum` and difference
/// `difference` (zigzag values).
std::vector<std::uint8_t> uniform_codes(int bins, std::uint32_t sum, std::uint32_t difference, int rows = kDescriptorCount) {
  Bits bits;
  for (int row = 0; row < rows; ++row) {
    row_head(bits, bins, 0, bins);
    for (int b = 0; b < bins; ++b) bits.unary(sum);
    for (int b = 0; b < bins; ++b) bits.unary(difference);
  }
  return bits.bytes;
}

}  // namespace

TEST_CASE("compact features: a computed shape's features come back bit for bit, in under a quarter of the feature blob") {
  FeatureOptions o;
  o.spectral = true;
  o.descriptor_base_points = 300;
  o.threads = 1;
  const Mesh mesh = synth::scanned_chess_piece(synth::ChessPiece::kRook, synth::random_chess_style(3), 5);
  auto f = Processor(o).features(mesh);
  REQUIRE_MESSAGE(f.ok(), f.status().to_string());
  REQUIRE(f->descriptors);
  CHECK(on_histogram_grid(f->descriptors->first));  // compute_descriptors leaves them on the grid
  CHECK(on_histogram_grid(f->descriptors->second));
  auto compact = io::encode_compact_features(*f, o);
  REQUIRE_MESSAGE(compact.ok(), compact.status().to_string());
  const std::vector<std::uint8_t> blob = serialize_features(*f, o);
  MESSAGE("compact ", compact->size(), " B, feature blob ", blob.size(), " B");
  CHECK(compact->size() * 4 < blob.size());
  auto read = io::decode_compact_features(*compact);
  REQUIRE_MESSAGE(read.ok(), read.status().to_string());
  check_same(*read, *f, o);
  // The store's pair: the compact form for these, read back by its magic.
  CHECK(io::stored_features(*f, o) == *compact);
  auto stored = io::read_stored_features(io::stored_features(*f, o));
  REQUIRE(stored.ok());
  check_same(*stored, *f, o);
  // Without histograms (an outline model) the blob holds the rest alone.
  FeatureOptions outline_only = o;
  outline_only.descriptors = outline_only.spectral = false;
  ShapeFeatures bare = *f;
  bare.descriptors.reset(), bare.shape_dna.reset(), bare.adf_signature.reset();
  auto plain = io::decode_compact_features(*io::encode_compact_features(bare, outline_only));
  REQUIRE(plain.ok());
  check_same(*plain, bare, outline_only);
}

TEST_CASE("compact features: histograms off the grid are refused, and a store keeps them as a feature blob, exactly") {
  FeatureOptions o;
  ShapeFeatures f = synth::synthetic_shape_features(2, 3, o, 7);
  REQUIRE(f.descriptors);
  REQUIRE(io::encode_compact_features(f, o).ok());
  f.descriptors->second(4, 7) += 1e-9;  // what an older build or a binding's own histograms hold
  CHECK_FALSE(on_histogram_grid(f.descriptors->second));
  CHECK(io::encode_compact_features(f, o).status().code() == ErrorCode::kInvalidArgument);
  const auto stored = io::stored_features(f, o);
  CHECK(std::memcmp(stored.data(), "TSFB", 4) == 0);
  auto read = io::read_stored_features(stored);
  REQUIRE(read.ok());
  check_same(*read, f, o);
  // Histograms of the wrong shape for the options: refused too.
  FeatureOptions other = o;
  other.descriptor_bins = 16;
  CHECK(io::encode_compact_features(synth::synthetic_shape_features(2, 3, o, 7), other).status().code() == ErrorCode::kInvalidArgument);
}

TEST_CASE("compact features: every damaged or truncated blob is refused with an error") {
  FeatureOptions o;
  o.spectral = true;
  const ShapeFeatures f = synth::synthetic_shape_features(1, 2, o, 7);
  const std::vector<std::uint8_t> good = *io::encode_compact_features(f, o);
  REQUIRE(io::decode_compact_features(good).ok());
  for (std::size_t i = 0; i < good.size(); i += 7) {
    std::vector<std::uint8_t> bad = good;
    bad[i] ^= 0x5a;
    CHECK(!io::decode_compact_features(bad).ok());
  }
  for (std::size_t n = 0; n < good.size(); n += 13) {
    CHECK(!io::decode_compact_features(std::span(good).first(n)).ok());
  }
  Limits tight;
  tight.max_input_bytes = good.size() - 1;
  CHECK(io::decode_compact_features(good, tight).status().code() == ErrorCode::kLimitExceeded);
  // The other format's magic: refused by this reader, read by the store's.
  CHECK(io::decode_compact_features(serialize_features(f, o)).status().code() == ErrorCode::kParseError);
}

TEST_CASE("compact features: codes with a right CRC but values off the grid or outside [0, 1], a range past the bins or too few codes are kCorrupted") {
  FeatureOptions o;
  const ShapeFeatures f = synth::synthetic_shape_features(1, 2, o, 7);
  const int bins = o.descriptor_bins;
  // The construction with good codes reads: the test's forgery is a faithful one.
  auto zeros = io::decode_compact_features(with_codes(f, o, uniform_codes(bins, 0, 0)));
  REQUIRE_MESSAGE(zeros.ok(), zeros.status().to_string());
  CHECK(zeros->features.descriptors->first.isZero(0.0));
  // Every sum 0 and every difference +1 (zigzag 2): a value of half a grid step.
  auto half = io::decode_compact_features(with_codes(f, o, uniform_codes(bins, 0, 2)));
  CHECK(half.status().code() == ErrorCode::kCorrupted);
  CHECK(half.status().message().find("off the grid") != std::string::npos);
  // A first sum of 2 grid units and a half: values above 1.
  Bits large;
  row_head(large, bins, 0, bins);
  large.put(0, 32), large.put(2 * (2 * kHistogramGrid + 1), 32);  // the escape: 32 zero bits, then the value
  for (int b = 1; b < 2 * bins; ++b) large.unary(0);
  for (int row = 1; row < kDescriptorCount; ++row) row_head(large, bins, 0, 0);  // empty rows
  auto above = io::decode_compact_features(with_codes(f, o, large.bytes));
  CHECK(above.status().code() == ErrorCode::kCorrupted);
  CHECK(above.status().message().find("off the grid") != std::string::npos);
  // A row's range past its bins.
  Bits past;
  row_head(past, bins, 1, bins);
  for (int b = 0; b < 2 * bins; ++b) past.unary(0);
  for (int row = 1; row < kDescriptorCount; ++row) row_head(past, bins, 0, 0);
  auto beyond = io::decode_compact_features(with_codes(f, o, past.bytes));
  CHECK(beyond.status().code() == ErrorCode::kCorrupted);
  CHECK(beyond.status().message().find("past its bins") != std::string::npos);
  // Codes for half the rows only, and none at all.
  CHECK(io::decode_compact_features(with_codes(f, o, uniform_codes(bins, 0, 0, kDescriptorCount / 2))).status().code() ==
        ErrorCode::kCorrupted);
  CHECK(io::decode_compact_features(with_codes(f, o, {})).status().code() == ErrorCode::kCorrupted);
  // Any one bit of real codes flipped (the CRC made right): refused, or read as values on the grid.
  const std::vector<std::uint8_t> good = *io::encode_compact_features(f, o);
  auto real = io::decode_compact_features(good);
  REQUIRE(real.ok());
  int refused = 0, read = 0;
  ShapeFeatures rest = f;
  rest.descriptors.reset();
  const std::size_t codes_at = io::encode_compact_features(rest, o)->size();  // where with_codes puts them
  for (std::size_t bit = 8 * codes_at; bit < 8 * (good.size() - 4); bit += 5) {
    std::vector<std::uint8_t> bad(good.begin(), good.end() - 4);
    bad[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    const std::uint32_t crc = crc32c(bad);
    for (int i = 0; i < 4; ++i) bad.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));
    auto flipped = io::decode_compact_features(bad);
    if (!flipped.ok()) {
      ++refused;
      continue;
    }
    ++read;
    CHECK(on_histogram_grid(flipped->features.descriptors->first));
    CHECK(on_histogram_grid(flipped->features.descriptors->second));
  }
  MESSAGE(refused, " flips refused, ", read, " read as other values");
  CHECK(refused > 0);
}
