// The SQLite library store (adapters/src/sqlite_library.cpp): the store contract, persistence
// across opens, and refusals — foreign files left byte for byte as they were, another
// application's database, a newer schema, a damaged file or blob, a missing or empty file.
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "support/library_contract.h"
#include "support/temp_path.h"
#include "turnstyle/io/sqlite_library.h"

using namespace turnstyle;
using io::LibraryAccess;
using io::SqliteLibrary;

namespace {

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// Runs SQL on a database file directly (not through the store).
void raw_sql(const std::filesystem::path& p, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(p.string().c_str(), &db) == SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error != nullptr ? error : "";
  sqlite3_free(error);
  sqlite3_close(db);
  REQUIRE_MESSAGE(rc == SQLITE_OK, message);
}

void remove_library(const std::filesystem::path& p) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + suffix);
}

}  // namespace

TEST_CASE("sqlite library: the store contract, and everything there after reopening") {
  const auto path = test::temp_path("library_contract", ".db");
  remove_library(path);
  {
    auto store = SqliteLibrary::open(path, LibraryAccess::kCreate);
    REQUIRE_MESSAGE(store.ok(), store.status().to_string());
    test::check_library_contract(**store);
  }
  auto reopened = SqliteLibrary::open(path, LibraryAccess::kReadOnly);
  REQUIRE_MESSAGE(reopened.ok(), reopened.status().to_string());
  auto summary = summarize(**reopened);
  REQUIRE(summary.ok());
  CHECK(summary->shapes == 4);
  CHECK((**(*reopened)->get_blob("model x")).size() == 1);
  int entries = 0;  // the signature index the contract left
  REQUIRE((*reopened)->scan_index("index a", {}, [&](IndexEntry&&) { return ++entries, Status(); }).ok());
  CHECK(entries == 1);
  LibraryShape s{0, "x.glb", test::fake_sha256(77), "s", "f", {}, test::synthetic_features(77, {})};
  CHECK_FALSE((*reopened)->add(s).ok());  // read-only
  auto writable = SqliteLibrary::open(path, LibraryAccess::kReadWrite);
  REQUIRE(writable.ok());
  CHECK((*writable)->add(s).ok());
  remove_library(path);
}

TEST_CASE("sqlite library: foreign, other, newer, empty and missing files are refused and left as they were") {
  const auto path = test::temp_path("library_refusals", ".db");
  remove_library(path);
  CHECK(SqliteLibrary::open(path, LibraryAccess::kReadOnly).status().code() == ErrorCode::kNotFound);
  CHECK(SqliteLibrary::open(path, LibraryAccess::kReadWrite).status().code() == ErrorCode::kNotFound);
  CHECK_FALSE(std::filesystem::exists(path));
  // Not an SQLite file: a manifest, a short file, a file that starts like a journal.
  for (const std::string& text : {std::string("path,style,function\na.glb,s,f\n"), std::string("SQLite"), std::string("TSJR\1\0\0\0", 8)}) {
    std::ofstream(path, std::ios::binary) << text;
    for (LibraryAccess access : {LibraryAccess::kReadOnly, LibraryAccess::kReadWrite, LibraryAccess::kCreate}) {
      const auto r = SqliteLibrary::open(path, access);
      CHECK(r.status().code() == ErrorCode::kUnsupported);
      CHECK(r.status().message().find("not an SQLite database") != std::string::npos);
    }
    CHECK(file_bytes(path) == text);
  }
  // Another application's database.
  std::filesystem::remove(path);
  raw_sql(path, "PRAGMA application_id=7; CREATE TABLE t(x); INSERT INTO t VALUES(1);");
  const std::string theirs = file_bytes(path);
  for (LibraryAccess access : {LibraryAccess::kReadOnly, LibraryAccess::kReadWrite, LibraryAccess::kCreate}) {
    const auto r = SqliteLibrary::open(path, access);
    CHECK(r.status().code() == ErrorCode::kUnsupported);
    CHECK(r.status().message().find("another application") != std::string::npos);
  }
  CHECK(file_bytes(path) == theirs);
  CHECK_FALSE(std::filesystem::exists(path.string() + "-wal"));
  // An empty file: not a library to read, a new library to create.
  remove_library(path);
  std::ofstream(path).close();
  CHECK(SqliteLibrary::open(path, LibraryAccess::kReadOnly).status().code() == ErrorCode::kUnsupported);
  REQUIRE(SqliteLibrary::open(path, LibraryAccess::kCreate).ok());
  REQUIRE(SqliteLibrary::open(path, LibraryAccess::kReadOnly).ok());
  // A newer schema.
  raw_sql(path, "PRAGMA user_version=99;");
  const auto newer = SqliteLibrary::open(path, LibraryAccess::kReadWrite);
  CHECK(newer.status().code() == ErrorCode::kUnsupported);
  CHECK(newer.status().message().find("newer") != std::string::npos);
  remove_library(path);
}

TEST_CASE("sqlite library: a version-1 file is read as it is and migrated to the current version when opened for writing") {
  const auto path = test::temp_path("library_migration", ".db");
  remove_library(path);
  {
    auto store = SqliteLibrary::open(path, LibraryAccess::kCreate);
    REQUIRE(store.ok());
    CHECK((*store)->schema_version() == io::kLibrarySchemaVersion);
    for (int i = 0; i < 3; ++i) {
      REQUIRE((*store)->add({0, "s" + std::to_string(i), test::fake_sha256(i), "a" + std::to_string(i), i == 1 ? "rook" : "pawn", {},
                             test::synthetic_features(static_cast<std::uint64_t>(i), {})})
                  .ok());
    }
  }
  // What version 1 wrote: no function or style index, no blobs table, no signature indexes.
  raw_sql(path, "DROP INDEX shapes_function; DROP INDEX shapes_style; DROP TABLE blobs; DROP TABLE index_entries; DROP TABLE indexes; "
                "PRAGMA user_version=1; PRAGMA wal_checkpoint(TRUNCATE);");
  {
    auto old = SqliteLibrary::open(path, LibraryAccess::kReadOnly);
    REQUIRE_MESSAGE(old.ok(), old.status().to_string());
    CHECK((*old)->schema_version() == 1);
    CHECK_FALSE((*old)->get_blob("anything")->has_value());
    int entries = 0;
    REQUIRE((*old)->scan_index("index 3d x", {}, [&](IndexEntry&&) { return ++entries, Status(); }).ok());
    CHECK(entries == 0);
    int pawns = 0;
    REQUIRE((*old)->scan({.functions = {"pawn"}}, [&](const LibraryShape&) { return ++pawns, Status(); }).ok());
    CHECK(pawns == 2);
  }
  {
    auto migrated = SqliteLibrary::open(path, LibraryAccess::kReadWrite);
    REQUIRE_MESSAGE(migrated.ok(), migrated.status().to_string());
    CHECK((*migrated)->schema_version() == io::kLibrarySchemaVersion);
    REQUIRE((*migrated)->put_blob("model x", std::vector<std::uint8_t>{9}).ok());
    const std::vector<IndexEntry> one = {{1, 0, "", "", {1, 2}}};
    REQUIRE((*migrated)->put_index("index x", std::vector<std::uint8_t>{7}, one).ok());
    CHECK(summarize(**migrated)->shapes == 3);
  }
  auto again = SqliteLibrary::open(path, LibraryAccess::kReadOnly);
  REQUIRE(again.ok());
  CHECK((*again)->schema_version() == io::kLibrarySchemaVersion);
  CHECK(**(*again)->get_blob("model x") == std::vector<std::uint8_t>{9});
  std::vector<IndexEntry> read;
  REQUIRE((*again)->scan_index("index x", {}, [&](IndexEntry&& e) { return read.push_back(std::move(e)), Status(); }).ok());
  REQUIRE(read.size() == 1);
  CHECK(read[0].style == "a0");  // shape 1's labels, not the entry's
  CHECK(read[0].function == "pawn");
  CHECK(read[0].code == std::vector<std::int8_t>{1, 2});
  remove_library(path);
}

TEST_CASE("sqlite library: damage is reported, never a crash or a partial answer") {
  const auto path = test::temp_path("library_damage", ".db");
  remove_library(path);
  {
    auto store = SqliteLibrary::open(path, LibraryAccess::kCreate);
    REQUIRE(store.ok());
    for (int i = 0; i < 100; ++i) {
      REQUIRE((*store)->add({0, "s" + std::to_string(i), test::fake_sha256(i), "a", "b", {}, test::synthetic_features(static_cast<std::uint64_t>(i), {})}).ok());
    }
  }
  raw_sql(path, "PRAGMA wal_checkpoint(TRUNCATE);");
  // A damaged feature blob: the visit stops there and names the shape, its predecessors
  // visited with their features as stored, however many workers decode (id 70 lies in the
  // second chunk of rows that a scan decodes together).
  raw_sql(path, "UPDATE shapes SET features = substr(features, 1, 100) WHERE id IN (7, 70);");
  {
    auto store = SqliteLibrary::open(path, LibraryAccess::kReadOnly);
    REQUIRE(store.ok());
    for (unsigned threads : {1u, 2u, 0u}) {
      CAPTURE(threads);
      int visited = 0;
      const Status s = (*store)->scan({.threads = threads}, [&](const LibraryShape&) { return ++visited, Status(); });
      CHECK(s.code() == ErrorCode::kCorrupted);
      CHECK(s.message().find("shape 7 (s6)") != std::string::npos);
      CHECK(visited == 6);
      std::vector<std::int64_t> ids;
      const Status later = (*store)->scan({.ids = std::vector<std::int64_t>{9, 30, 8, 69, 70, 71}, .threads = threads}, [&](LibraryShape&& shape) {
        const ShapeFeatures stored = test::synthetic_features(static_cast<std::uint64_t>(shape.id - 1), {});  // as added: compact or not
        CHECK(shape.features.descriptors->first == stored.descriptors->first);
        CHECK(shape.features.descriptors->second == stored.descriptors->second);
        CHECK(shape.features.shape_dna == stored.shape_dna);
        return ids.push_back(shape.id), Status();
      });
      CHECK(later.code() == ErrorCode::kCorrupted);
      CHECK(later.message().find("shape 70 (s69)") != std::string::npos);
      CHECK(ids == std::vector<std::int64_t>{8, 9, 30, 69});
      ids.clear();  // a visitor's error stops the scan too, with nothing visited after it
      const Status stopped = (*store)->scan({.ids = std::vector<std::int64_t>{8, 9, 30}, .threads = threads}, [&](LibraryShape&& shape) {
        ids.push_back(shape.id);
        return shape.id == 9 ? Status(ErrorCode::kNotFound, "enough") : Status();
      });
      CHECK(stopped.code() == ErrorCode::kNotFound);
      CHECK(ids == std::vector<std::int64_t>{8, 9});
    }
    auto counts = summarize(**store);  // counts read no blob, so the damage does not stop them
    REQUIRE(counts.ok());
    CHECK(counts->shapes == 100);
  }
  // Pages overwritten in the middle of the file: refused on open or on reading, with an error.
  raw_sql(path, "PRAGMA wal_checkpoint(TRUNCATE);");
  std::string bytes = file_bytes(path);
  REQUIRE(bytes.size() > 3 * 4096);
  for (std::size_t i = 4096 + 100; i < bytes.size() - 100; i += 997) bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  auto damaged = SqliteLibrary::open(path, LibraryAccess::kReadOnly);
  if (damaged.ok()) {
    CHECK_FALSE(summarize(**damaged).ok());
  } else {
    CHECK((damaged.status().code() == ErrorCode::kCorrupted || damaged.status().code() == ErrorCode::kUnsupported));
  }
  // Checked only on reading (what a query opens with): the open may succeed, the read may not.
  auto unchecked = SqliteLibrary::open(path, LibraryAccess::kReadOnly, io::IntegrityCheck::kOnRead);
  if (unchecked.ok()) {
    const Status read = (*unchecked)->for_each([](const LibraryShape&) { return Status(); });
    CHECK_FALSE(read.ok());
    CHECK((read.code() == ErrorCode::kCorrupted || read.code() == ErrorCode::kIoError || read.code() == ErrorCode::kInternal));
  }
  remove_library(path);
}
