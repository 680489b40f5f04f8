// The little-endian byte codec of every file format (bytes.h): matrices round-trip, and a
// header cannot make the reader allocate or loop beyond what the bytes and the bound allow.
#include <doctest/doctest.h>

#include "turnstyle/base/bytes.h"

using namespace turnstyle;

TEST_CASE("bytes: matrices round-trip, and sizes beyond the bound or the bytes are refused") {
  Eigen::MatrixXd m(3, 2);
  m << 1, 2, 3, 4, 5, -6.5;
  ByteWriter w;
  w.matrix(m);
  ByteReader r(w.bytes(), "test");
  auto back = r.matrix("m", 6);
  REQUIRE(back.ok());
  CHECK(*back == m);
  ByteReader small(w.bytes(), "test");
  CHECK(small.matrix("m", 5).status().code() == ErrorCode::kParseError);  // 6 entries > 5
  // A header claiming more entries than there are bytes.
  ByteWriter big;
  big.u32(1000);
  big.u32(1000);
  ByteReader short_read(big.bytes(), "test");
  CHECK_FALSE(short_read.matrix("m", 1u << 30).ok());
}

TEST_CASE("bytes: an empty matrix may not claim a side longer than the bound (fuzz_blobs regression)") {
  for (const auto& [rows, cols] : {std::pair<std::uint32_t, std::uint32_t>{0, 4000000000u}, {4000000000u, 0}}) {
    ByteWriter w;
    w.u32(rows);
    w.u32(cols);
    ByteReader r(w.bytes(), "test");
    const auto m = r.matrix("weights", 56);
    CHECK(m.status().code() == ErrorCode::kParseError);
    CHECK(m.status().message().find("exceeds") != std::string::npos);
  }
  // Empty matrices within the bound are read as written (a vector of 0 entries is 0 × 1).
  for (const auto& [rows, cols] : {std::pair<std::uint32_t, std::uint32_t>{0, 1}, {0, 0}, {7, 0}}) {
    ByteWriter w;
    w.u32(rows);
    w.u32(cols);
    ByteReader r(w.bytes(), "test");
    const auto m = r.matrix("m", 7);
    REQUIRE(m.ok());
    CHECK(m->rows() == rows);
    CHECK(m->cols() == cols);
  }
  ByteWriter w;
  w.u32(0);
  w.u32(1);
  ByteReader zero_bound(w.bytes(), "test");
  CHECK(zero_bound.matrix("m", 0).ok());  // an empty vector where none may have entries
}
