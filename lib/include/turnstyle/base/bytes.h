// Little-endian binary writing and bounds-checked reading of borrowed bytes, for turnstyle's
// own versioned file formats (models, descriptor sets, eigenbases). The reader never
// allocates from a size field before checking it against the bytes that remain.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>
#include <Eigen/Core>
#include "turnstyle/base/status.h"

namespace turnstyle {

/// Appends little-endian values to a byte vector.
class ByteWriter {
 public:
  void u8(std::uint8_t v) { bytes_.push_back(v); }
  void u32(std::uint32_t v);
  void u64(std::uint64_t v);
  void f64(double v);
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  /// The 4 bytes of a file magic such as "TSMD".
  void magic(const char (&m)[5]);
  /// u32 length, then the bytes.
  void string(const std::string& s);
  /// A count, then each string.
  void strings(const std::vector<std::string>& list);
  /// u32 rows, u32 cols, then column-major doubles.
  void matrix(const Eigen::MatrixXd& m);
  void vector(const Eigen::VectorXd& v) { matrix(v); }
  /// The bytes as they are (no length).
  void raw(std::span<const std::uint8_t> bytes) { bytes_.insert(bytes_.end(), bytes.begin(), bytes.end()); }
  /// Appends the CRC-32C of everything written so far.
  void crc();
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  std::vector<std::uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<std::uint8_t> bytes_;
};

/// Reads what ByteWriter writes from borrowed bytes. Each read fails with kParseError naming
/// `what` once the input runs out; sizes are checked against the remaining bytes first.
class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::string context) : bytes_(bytes), context_(std::move(context)) {}
  Result<std::uint8_t> u8(const char* what);
  Result<std::uint32_t> u32(const char* what);
  Result<std::uint64_t> u64(const char* what);
  /// A u32 that must be 0 or 1 (kParseError otherwise).
  Result<bool> flag(const char* what);
  /// The next `count` bytes, borrowed (checked against what remains first).
  Result<std::span<const std::uint8_t>> raw(const char* what, std::size_t count);
  Result<double> f64(const char* what);
  Result<std::int32_t> i32(const char* what);
  Result<std::string> string(const char* what, std::size_t max_length = 1 << 16);
  /// What ByteWriter::strings wrote; the count is bounded by the bytes left.
  Result<std::vector<std::string>> strings(const char* what, std::size_t max_length = 1 << 16);
  /// A matrix of at most max_elements entries, all finite, neither side longer than
  /// max(max_elements, 1) (also when it is empty).
  Result<Eigen::MatrixXd> matrix(const char* what, std::size_t max_elements);
  Result<Eigen::VectorXd> vector(const char* what, std::size_t max_elements);
  /// Checks the 4-byte magic.
  Status magic(const char (&expected)[5]);
  /// Checks that the trailing 4 bytes are the CRC-32C of all before them (call first).
  Status verify_crc();
  std::size_t remaining() const { return bytes_.size() - position_ - trailer_; }
  std::size_t position() const { return position_; }
  /// Error unless everything up to the CRC has been read.
  Status finish() const;

 private:
  Status need(std::size_t count, const char* what) const;
  std::span<const std::uint8_t> bytes_;
  std::size_t position_ = 0;
  std::size_t trailer_ = 0;
  std::string context_;
};

}  // namespace turnstyle
