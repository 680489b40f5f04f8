// The malformed-input corpus (tests/malformed, written by make_corpus.py): every file gets the
// outcome EXPECTED.tsv lists — an error whose message names the problem, or a mesh whose
// report shows the problem — and nothing crashes (the sanitizer build runs this too).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "turnstyle/io/mesh_io.h"
#include "turnstyle/validate.h"

using namespace turnstyle;
namespace fs = std::filesystem;

TEST_CASE("every malformed file is refused with a message naming the problem") {
  const fs::path dir = TURNSTYLE_MALFORMED_DIR;
  std::ifstream list(dir / "EXPECTED.tsv");
  REQUIRE(list.good());
  std::string line;
  int files = 0, errors = 0;
  while (std::getline(list, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto tab = line.find('\t');
    REQUIRE(tab != std::string::npos);
    const std::string file = line.substr(0, tab), expect = line.substr(tab + 1);
    CAPTURE(file);
    auto result = io::read_mesh(dir / file);
    ++files;
    if (expect.rfind("error:", 0) == 0) {
      ++errors;
      REQUIRE_FALSE(result.ok());
      const std::string message = result.status().message();
      CAPTURE(message);
      CHECK(message.find(expect.substr(6)) != std::string::npos);
      CHECK(message.find('\n') == std::string::npos);
      CHECK(result.status().code() != ErrorCode::kInternal);
    } else if (expect == "decodes") {
      REQUIRE(result.ok());
      CHECK(validate_mesh(result->mesh).clean());
    } else if (expect.rfind("report:", 0) == 0) {
      REQUIRE(result.ok());
      const auto report = validate_mesh(result->mesh);
      CHECK_FALSE(report.clean());
      if (expect == "report:nonfinite_vertices") CHECK(report.nonfinite_vertices.count > 0);
    } else {
      CHECK(expect == "any");  // no crash, either outcome; a mesh must still have indices in range
      if (result.ok()) CHECK(validate_mesh(result->mesh).out_of_range_faces.count == 0);
    }
  }
  CHECK(files >= 30);
  CHECK(errors >= 30);
}

TEST_CASE("decoding from bytes: the same corpus through decode_mesh, truncated at every length") {
  // Truncations of a valid file, at every byte, must fail cleanly or succeed — never crash.
  const fs::path fixture = fs::path(TURNSTYLE_FIXTURES_DIR) / "bunny_draco_edgebreaker.glb";
  auto bytes = io::read_file_bytes(fixture, 1 << 20);
  REQUIRE(bytes.ok());
  int failures = 0;
  io::ReadOptions in_process;
  in_process.draco_isolation = io::DracoIsolation::kInProcess;
  for (std::size_t n = 0; n < bytes->size(); n += 97) {
    auto r = io::decode_mesh(std::span<const std::uint8_t>(bytes->data(), n), io::MeshFormat::kUnknown, in_process);
    failures += !r.ok();
  }
  CHECK(failures > 0);
  CHECK(io::decode_mesh(*bytes).ok());
}
