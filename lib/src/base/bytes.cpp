#include "turnstyle/base/bytes.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "turnstyle/base/checksum.h"

namespace turnstyle {

void ByteWriter::u32(std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void ByteWriter::u64(std::uint64_t v) {
  for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void ByteWriter::f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }

void ByteWriter::magic(const char (&m)[5]) {
  for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<std::uint8_t>(m[i]));
}

void ByteWriter::string(const std::string& s) {
  u32(static_cast<std::uint32_t>(s.size()));
  for (char c : s) bytes_.push_back(static_cast<std::uint8_t>(c));
}

void ByteWriter::matrix(const Eigen::MatrixXd& m) {
  u32(static_cast<std::uint32_t>(m.rows()));
  u32(static_cast<std::uint32_t>(m.cols()));
  for (Eigen::Index i = 0; i < m.size(); ++i) f64(m.data()[i]);
}

void ByteWriter::crc() { u32(crc32c(bytes_)); }

Status ByteReader::need(std::size_t count, const char* what) const {
  if (count > remaining()) {
    return Status(ErrorCode::kParseError, context_ + ": truncated at " + what + " (" + std::to_string(count) + " bytes needed, " +
                                              std::to_string(remaining()) + " left)");
  }
  return Status();
}

Result<std::uint8_t> ByteReader::u8(const char* what) {
  TS_RETURN_IF_ERROR(need(1, what));
  return bytes_[position_++];
}

Result<std::span<const std::uint8_t>> ByteReader::raw(const char* what, std::size_t count) {
  TS_RETURN_IF_ERROR(need(count, what));
  const auto out = bytes_.subspan(position_, count);
  position_ += count;
  return out;
}

Result<std::uint32_t> ByteReader::u32(const char* what) {
  TS_RETURN_IF_ERROR(need(4, what));
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(bytes_[position_ + static_cast<std::size_t>(i)]) << (8 * i);
  position_ += 4;
  return v;
}

Result<bool> ByteReader::flag(const char* what) {
  TS_ASSIGN_OR_RETURN(std::uint32_t v, u32(what));
  if (v > 1) return Status(ErrorCode::kParseError, context_ + ": bad flag for " + what);
  return v == 1;
}

Result<std::uint64_t> ByteReader::u64(const char* what) {
  TS_RETURN_IF_ERROR(need(8, what));
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(bytes_[position_ + static_cast<std::size_t>(i)]) << (8 * i);
  position_ += 8;
  return v;
}

Result<double> ByteReader::f64(const char* what) {
  TS_ASSIGN_OR_RETURN(std::uint64_t bits, u64(what));
  return std::bit_cast<double>(bits);
}

Result<std::int32_t> ByteReader::i32(const char* what) {
  TS_ASSIGN_OR_RETURN(std::uint32_t v, u32(what));
  return static_cast<std::int32_t>(v);
}

void ByteWriter::strings(const std::vector<std::string>& list) {
  u32(static_cast<std::uint32_t>(list.size()));
  for (const std::string& s : list) string(s);
}

Result<std::vector<std::string>> ByteReader::strings(const char* what, std::size_t max_length) {
  TS_ASSIGN_OR_RETURN(std::uint32_t count, u32(what));
  if (count > remaining() / 4) return Status(ErrorCode::kParseError, context_ + ": " + what + " count exceeds the bytes left");
  std::vector<std::string> out;
  for (std::uint32_t i = 0; i < count; ++i) {
    TS_ASSIGN_OR_RETURN(std::string s, string(what, max_length));
    out.push_back(std::move(s));
  }
  return out;
}

Result<std::string> ByteReader::string(const char* what, std::size_t max_length) {
  TS_ASSIGN_OR_RETURN(std::uint32_t length, u32(what));
  if (length > max_length) return Status(ErrorCode::kParseError, context_ + ": " + what + " longer than " + std::to_string(max_length));
  TS_RETURN_IF_ERROR(need(length, what));
  std::string s(reinterpret_cast<const char*>(bytes_.data() + position_), length);
  position_ += length;
  return s;
}

Result<Eigen::MatrixXd> ByteReader::matrix(const char* what, std::size_t max_elements) {
  TS_ASSIGN_OR_RETURN(std::uint32_t rows, u32(what));
  TS_ASSIGN_OR_RETURN(std::uint32_t cols, u32(what));
  const std::uint64_t count = static_cast<std::uint64_t>(rows) * cols;
  // An empty matrix may not claim a huge side either: Eigen's loops over a 0 × 4·10⁹ matrix
  // walk every column (found by fuzz_blobs: a 343-byte blob took seconds).
  const std::uint64_t side = std::max<std::uint64_t>(max_elements, 1);
  if (count > max_elements || rows > side || cols > side) {
    return Status(ErrorCode::kParseError, context_ + ": " + what + " of " + std::to_string(rows) + " × " + std::to_string(cols) +
                                              " exceeds " + std::to_string(max_elements) + " entries");
  }
  TS_RETURN_IF_ERROR(need(static_cast<std::size_t>(count) * 8, what));
  Eigen::MatrixXd m(rows, cols);
  const std::uint8_t* in = bytes_.data() + position_;
  if constexpr (std::endian::native == std::endian::little) {
    if (m.size() > 0) std::memcpy(m.data(), in, static_cast<std::size_t>(m.size()) * 8);  // the file is little-endian too
  } else {
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      std::uint64_t v = 0;
      for (int b = 0; b < 8; ++b) v |= static_cast<std::uint64_t>(in[8 * i + b]) << (8 * b);
      m.data()[i] = std::bit_cast<double>(v);
    }
  }
  position_ += static_cast<std::size_t>(m.size()) * 8;
  if (!m.allFinite()) return Status(ErrorCode::kCorrupted, context_ + ": non-finite value in " + what);
  return m;
}

Result<Eigen::VectorXd> ByteReader::vector(const char* what, std::size_t max_elements) {
  TS_ASSIGN_OR_RETURN(Eigen::MatrixXd m, matrix(what, max_elements));
  if (m.cols() != 1 && m.size() != 0) return Status(ErrorCode::kParseError, context_ + ": " + what + " is not a column vector");
  return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(m.data(), m.size()));
}

Status ByteReader::magic(const char (&expected)[5]) {
  TS_RETURN_IF_ERROR(need(4, "magic"));
  if (std::memcmp(bytes_.data() + position_, expected, 4) != 0) return Status(ErrorCode::kParseError, context_ + ": bad magic");
  position_ += 4;
  return Status();
}

Status ByteReader::verify_crc() {
  if (bytes_.size() < 4) return Status(ErrorCode::kParseError, context_ + ": truncated (no checksum)");
  const std::size_t end = bytes_.size() - 4;
  std::uint32_t stored = 0;
  for (int i = 0; i < 4; ++i) stored |= static_cast<std::uint32_t>(bytes_[end + static_cast<std::size_t>(i)]) << (8 * i);
  if (crc32c(bytes_.first(end)) != stored) return Status(ErrorCode::kCorrupted, context_ + ": checksum mismatch");
  trailer_ = 4;
  return Status();
}

Status ByteReader::finish() const {
  if (remaining() != 0) return Status(ErrorCode::kParseError, context_ + ": " + std::to_string(remaining()) + " unexpected trailing bytes");
  return Status();
}

}  // namespace turnstyle
