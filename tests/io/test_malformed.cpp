// The malformed-input corpus (tests/malformed, written by make_corpus.py): every file gets the
// outcome EXPECTED.tsv lists — an error whose message names the problem, or a mesh whose
// report shows the problem — and nothing crashes (the sanitizer build runs this too).
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "turnstyle/io/mesh_io.h"
#include "turnstyle/mesh/validate.h"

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
      REQUIRE_MESSAGE(expect.size() > 6, "every error row names a part of its message");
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

TEST_CASE("every binary fixture cut short is refused with a one-line error — every length up to 256 bytes and in the last 256, 100 between (every 8th over 64 KiB)") {
  // The binary fixtures (GLB and Draco, third-party encoders): each declares its sizes, so no
  // prefix may decode. Lengths: every one below 256 bytes and within 256 of the end (headers
  // and the last chunk or attribute), and 100 evenly spaced ones between — a dense sample, not
  // every length, because Draco spends milliseconds on each cut raw stream (it allocates and
  // traverses from the header's counts before it runs out of bytes: ~20 ms for the 121 KB bunny)
  // and the sanitizer run has a budget. Files over 64 KiB take every 8th of those lengths; files
  // under 612 bytes are cut at every length.
  const fs::path fixtures = TURNSTYLE_FIXTURES_DIR;
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(fixtures)) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() && (ext == ".glb" || ext == ".drc")) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 10);
  io::ReadOptions in_process;
  in_process.draco_isolation = io::DracoIsolation::kInProcess;
  std::size_t cuts = 0;
  for (const fs::path& file : files) {
    CAPTURE(file.string());
    auto bytes = io::read_file_bytes(file, 1 << 24);
    REQUIRE(bytes.ok());
    const std::size_t size = bytes->size();
    std::vector<std::size_t> lengths;
    const std::size_t stride = size > (64u << 10) ? 8 : 1;
    for (std::size_t n = 0; n < size; n += stride) {
      if (n < 256 || n + 256 >= size) lengths.push_back(n);
    }
    for (std::size_t k = 1; k <= 100 && size > 512; k += stride) lengths.push_back(256 + (size - 512) * k / 101);
    const bool whole_decodes = io::decode_mesh(*bytes, io::MeshFormat::kUnknown, in_process).ok();
    for (const std::size_t n : lengths) {
      CAPTURE(n);
      auto r = io::decode_mesh(std::span<const std::uint8_t>(bytes->data(), n), io::MeshFormat::kUnknown, in_process);
      REQUIRE_FALSE(r.ok());
      const std::string message = r.status().message();
      CHECK(!message.empty());
      CHECK(message.find('\n') == std::string::npos);
      CHECK(r.status().code() != ErrorCode::kInternal);
      ++cuts;
    }
    // A point cloud (pc_color.drc) is refused whole as well; every other fixture decodes.
    CHECK(whole_decodes == (file.filename() != "pc_color.drc"));
  }
  MESSAGE(cuts, " truncations of ", files.size(), " fixtures refused");
}
