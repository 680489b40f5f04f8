// Dataset manifests: the `path,style,function` contract, quoting, and line-numbered errors.
#include <doctest/doctest.h>

#include "turnstyle/io/manifest.h"

using namespace turnstyle;
using namespace turnstyle::io;

TEST_CASE("manifest: rows, unknown labels, quoting, CRLF and a byte-order mark") {
  auto m = parse_manifest("\xEF\xBB\xBFpath,style,function\r\na.glb,set1,pawn\r\n\"dir, with comma/b.glb\",,\"ro\"\"ok\"\n\n/abs/c.drc,s,\n",
                          "/data");
  REQUIRE(m.ok());
  REQUIRE(m->size() == 3);
  CHECK((*m)[0].file == "/data/a.glb");
  CHECK((*m)[0].style == "set1");
  CHECK((*m)[1].path == "dir, with comma/b.glb");
  CHECK((*m)[1].style.empty());
  CHECK((*m)[1].function == "ro\"ok");
  CHECK((*m)[1].line == 3);
  CHECK((*m)[2].file == "/abs/c.drc");
  CHECK((*m)[2].function.empty());
  auto again = parse_manifest(format_manifest(*m), "/data");
  REQUIRE(again.ok());
  CHECK((*again)[1].path == (*m)[1].path);
  CHECK((*again)[1].function == (*m)[1].function);
}

TEST_CASE("manifest: a bad header, field count, empty path or open quote names the line") {
  struct Case {
    const char* text;
    const char* message;
  } cases[] = {
      {"file,style,function\n", "line 1: the header"},
      {"path,style,function\na.glb,s\n", "line 2: 2 fields"},
      {"path,style,function\na.glb,s,f\nb.glb,s,f,x\n", "line 3: 4 fields"},
      {"path,style,function\n,s,f\n", "line 2: empty path"},
      {"path,style,function\n\"a.glb,s,f\n", "line 2: unterminated quote"},
      {"path,style,function\n\"a\"x.glb,s,f\n", "line 2: text after a closing quote"},
      {"", "line 1: the header"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.text);
    auto m = parse_manifest(c.text, ".");
    REQUIRE_FALSE(m.ok());
    CHECK(m.status().code() == ErrorCode::kParseError);
    CHECK(m.status().message().find(c.message) != std::string::npos);
  }
  CHECK(read_manifest("/nonexistent/manifest.csv").status().code() != ErrorCode::kOk);
}
