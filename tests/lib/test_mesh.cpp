#include <doctest/doctest.h>

#include <cmath>

#include "support/meshes.h"
#include "turnstyle/base/random.h"
#include "turnstyle/base/status.h"
#include "turnstyle/mesh/mesh.h"

using namespace turnstyle;

namespace {
Result<int> half(int x) {
  if (x % 2) return Status(ErrorCode::kInvalidArgument, "odd");
  return x / 2;
}
Result<int> quarter(int x) {
  TS_ASSIGN_OR_RETURN(int h, half(x));
  TS_ASSIGN_OR_RETURN(int q, half(h));
  return q;
}
}  // namespace

TEST_CASE("Result carries a value or a named error, and the macros propagate it") {
  CHECK(quarter(8).value() == 2);
  const auto bad = quarter(6);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.status().code() == ErrorCode::kInvalidArgument);
  CHECK(bad.status().to_string() == "invalid_argument: odd");
  CHECK(Status(ErrorCode::kParseError, "x").with_context("file.ply").message() == "file.ply: x");
  CHECK(std::string(error_code_name(ErrorCode::kLimitExceeded)) == "limit_exceeded");
}

TEST_CASE("check_limit names the quantity, the value and the limit") {
  CHECK(check_limit("faces", 10, 10).ok());
  const Status s = check_limit("faces", 11, 10);
  CHECK(s.code() == ErrorCode::kLimitExceeded);
  CHECK(s.message() == "faces 11 exceeds the limit of 10");
}

TEST_CASE("face areas, normals and bounds of a unit square") {
  const Mesh m = test::square();
  const auto a = face_areas(m);
  CHECK(a(0) == doctest::Approx(0.5));
  CHECK(a(1) == doctest::Approx(0.5));
  CHECK(surface_area(m) == doctest::Approx(1.0));
  const auto n = face_normals(m);
  CHECK(n(0, 2) == doctest::Approx(1.0));
  const auto box = bounding_box(m);
  CHECK(box.max.x() == 1.0);
  CHECK(box.diagonal() == doctest::Approx(std::sqrt(2.0)));
}

TEST_CASE("check_mesh rejects empty meshes, bad indices, NaNs and oversize meshes") {
  CHECK(check_mesh(test::square()).ok());
  CHECK(check_mesh(Mesh{}).code() == ErrorCode::kDegenerateInput);
  Mesh bad = test::square();
  bad.triangles(1, 2) = 4;
  CHECK(check_mesh(bad).code() == ErrorCode::kInvalidArgument);
  bad = test::square();
  bad.positions(2, 1) = NAN;
  CHECK(check_mesh(bad).message().find("vertex 2") != std::string::npos);
  Limits small;
  small.max_faces = 1;
  CHECK(check_mesh(test::square(), small).code() == ErrorCode::kLimitExceeded);
}

TEST_CASE("concatenate offsets the second mesh's indices") {
  const Mesh m = concatenate(test::square(), test::tetrahedron());
  CHECK(m.num_vertices() == 8);
  CHECK(m.num_faces() == 6);
  CHECK(m.triangles(2, 0) == 4);
}

TEST_CASE("Rng is deterministic and its normals have unit variance") {
  Rng a(42), b(42), c(43);
  CHECK(a.next_u64() == b.next_u64());
  CHECK(a.next_u64() != c.next_u64());
  Rng r(7);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    sum += x;
    sum2 += x * x;
  }
  CHECK(std::abs(sum / n) < 0.01);
  CHECK(sum2 / n == doctest::Approx(1.0).epsilon(0.01));
  for (int i = 0; i < 1000; ++i) {
    const auto k = r.below(7);
    REQUIRE(k < 7);
  }
}
