#include "turnstyle/io/sqlite_library.h"

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <system_error>

#include "turnstyle/base/parallel.h"
#include "turnstyle/base/version.h"
#include "turnstyle/io/compact_features.h"
#include "turnstyle/shape/feature_blob.h"

namespace turnstyle::io {
namespace {

/// An error from the database, named by what was being done.
Status db_error(sqlite3* db, int rc, const std::string& what) {
  const int primary = rc & 0xff;
  const ErrorCode code = primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB ? ErrorCode::kCorrupted
                         : primary == SQLITE_FULL || primary == SQLITE_IOERR || primary == SQLITE_CANTOPEN || primary == SQLITE_READONLY ||
                                 primary == SQLITE_BUSY || primary == SQLITE_LOCKED
                             ? ErrorCode::kIoError
                             : ErrorCode::kInternal;
  return Status(code, "library: " + what + ": " + (db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc)));
}

/// A prepared statement, finalized on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) { rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Status prepared(const std::string& what) const { return rc_ == SQLITE_OK ? Status() : db_error(db_, rc_, what); }
  void text(int i, const std::string& s) { sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT); }
  void blob(int i, std::span<const std::uint8_t> b) { sqlite3_bind_blob(stmt_, i, b.data(), static_cast<int>(b.size()), SQLITE_TRANSIENT); }
  void integer_parameter(int i, std::int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  int step() { return sqlite3_step(stmt_); }
  void reset() { sqlite3_reset(stmt_); }
  std::int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }
  std::string column_text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)));
  }
  std::span<const std::uint8_t> column_blob(int c) const {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, c));
    return {p, p == nullptr ? 0 : static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c))};
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

Status exec(sqlite3* db, const char* sql, const std::string& what) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &message);
  if (rc == SQLITE_OK) return Status();
  Status s = db_error(db, rc, what);
  sqlite3_free(message);
  return s;
}

constexpr const char* kInsertEntry = "INSERT INTO index_entries(number, list, id, style, function, code) VALUES(?1, ?2, ?3, ?4, ?5, ?6)";

/// Inserts one index entry through `st` (prepared from kInsertEntry, reset here), inside the
/// caller's transaction.
Status insert_entry(sqlite3* db, Statement& st, std::int64_t number, const IndexEntry& e, const std::string& style, const std::string& function) {
  TS_RETURN_IF_ERROR(st.prepared("adding an index entry"));
  st.reset();
  st.integer_parameter(1, number);
  st.integer_parameter(2, e.list);
  st.integer_parameter(3, e.id);
  st.text(4, style);
  st.text(5, function);
  st.blob(6, {reinterpret_cast<const std::uint8_t*>(e.code.data()), e.code.size()});
  const int rc = st.step();
  if ((rc & 0xff) == SQLITE_CONSTRAINT) return Status(ErrorCode::kInvalidArgument, "library: shape " + std::to_string(e.id) + " is in the index twice");
  if (rc != SQLITE_DONE) return db_error(db, rc, "adding an index entry");
  return Status();
}

Result<std::int64_t> pragma_integer(sqlite3* db, const char* sql, const std::string& what) {
  Statement st(db, sql);
  TS_RETURN_IF_ERROR(st.prepared(what));
  const int rc = st.step();
  if (rc != SQLITE_ROW) return db_error(db, rc, what);
  return st.integer(0);
}

constexpr const char* kSchemaV1 =
    "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
    "CREATE TABLE shapes("
    "  id INTEGER PRIMARY KEY AUTOINCREMENT,"
    "  source TEXT NOT NULL,"
    "  sha256 TEXT NOT NULL,"
    "  style TEXT NOT NULL,"
    "  function TEXT NOT NULL,"
    "  options TEXT NOT NULL,"          // feature_options_key of the blob's options
    "  library_version TEXT NOT NULL,"  // turnstyle version that computed the features
    "  features BLOB NOT NULL,"         // stored_features: TSFC (compact, schema 4) or TSFB
    "  UNIQUE(sha256, options));"
    "CREATE INDEX shapes_source ON shapes(source);";

/// Version 1 → 2: an index for scans by options and function (a replacement query reads the
/// shapes of a few functions), and named blobs (what was learned from the shapes).
constexpr const char* kMigrationV2 =
    "CREATE INDEX shapes_function ON shapes(options, function);"
    "CREATE TABLE blobs(name TEXT PRIMARY KEY, value BLOB NOT NULL);";

/// Version 2 → 3: signature indexes (issue 39), and an index for scans by style. An index's entries are keyed by (index, list,
/// id) in a table without rowids, so that the entries of one list lie together in the file and a
/// query reads a few lists' pages, not the library's.
constexpr const char* kMigrationV3 =
    "CREATE TABLE indexes(number INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE);"
    "CREATE TABLE index_entries("
    "  number INTEGER NOT NULL,"
    "  list INTEGER NOT NULL,"
    "  id INTEGER NOT NULL,"  // shapes.id
    "  style TEXT NOT NULL,"
    "  function TEXT NOT NULL,"
    "  code BLOB NOT NULL,"
    "  PRIMARY KEY(number, list, id)) WITHOUT ROWID;"
    "CREATE UNIQUE INDEX index_entries_id ON index_entries(id, number);"  // one entry per shape and index
    "CREATE INDEX shapes_style ON shapes(options, style, function);";  // a replacement's candidate styles

/// Version 3 → 4: a shape's features may be a compact blob (TSFC, compact_features.h), which
/// builds before version 4 cannot read; the tables are unchanged and earlier blobs stay as
/// they are.
constexpr const char* kMigrationV4 = "";

/// True when the file holds something that is not an SQLite database (its first 16 bytes are
/// not the SQLite header); an empty or missing file is not foreign.
Result<bool> foreign_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return false;
  if (!std::filesystem::is_regular_file(path, ec)) return Status(ErrorCode::kInvalidArgument, "library: " + path.string() + " is not a file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Status(ErrorCode::kIoError, "library: " + path.string() + ": " + ec.message());
  if (size == 0) return false;
  std::ifstream in(path, std::ios::binary);
  std::array<char, 16> header{};
  in.read(header.data(), header.size());
  if (!in) return true;
  static constexpr char kHeader[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f', 'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};
  return !std::equal(header.begin(), header.end(), kHeader);
}

}  // namespace

Result<std::unique_ptr<SqliteLibrary>> SqliteLibrary::open(const std::filesystem::path& path, LibraryAccess access, IntegrityCheck integrity) {
  const std::string name = path.string();
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (!exists && access != LibraryAccess::kCreate) return Status(ErrorCode::kNotFound, "library: no such file: " + name);
  TS_ASSIGN_OR_RETURN(bool foreign, foreign_file(path));
  if (foreign) return Status(ErrorCode::kUnsupported, "library: " + name + " is not an SQLite database (left as it is)");
  const int flags = (access == LibraryAccess::kReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE) |
                    (access == LibraryAccess::kCreate ? SQLITE_OPEN_CREATE : 0) | SQLITE_OPEN_NOMUTEX;
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(name.c_str(), &raw, flags, nullptr);
  std::unique_ptr<SqliteLibrary> lib(new SqliteLibrary(raw, path));
  if (rc != SQLITE_OK) return db_error(raw, rc, "opening " + name);
  sqlite3_busy_timeout(raw, 10000);
  sqlite3_extended_result_codes(raw, 1);
  // Ownership first: nothing may be written to another application's database.
  TS_ASSIGN_OR_RETURN(std::int64_t app, pragma_integer(raw, "PRAGMA application_id", "reading the application id of " + name));
  TS_ASSIGN_OR_RETURN(std::int64_t version, pragma_integer(raw, "PRAGMA user_version", "reading the schema version of " + name));
  TS_ASSIGN_OR_RETURN(std::int64_t objects, pragma_integer(raw, "SELECT count(*) FROM sqlite_schema", "reading the schema of " + name));
  const bool fresh = app == 0 && version == 0 && objects == 0;
  if (fresh && access != LibraryAccess::kCreate) return Status(ErrorCode::kUnsupported, "library: " + name + " is an empty database, not a library");
  if (!fresh && app != kLibraryApplicationId) {
    return Status(ErrorCode::kUnsupported, "library: " + name + " is another application's SQLite database (application_id " +
                                               std::to_string(app) + "; left as it is)");
  }
  if (version > kLibrarySchemaVersion) {
    return Status(ErrorCode::kUnsupported, "library: " + name + " has schema version " + std::to_string(version) + ", newer than this build's " +
                                               std::to_string(kLibrarySchemaVersion));
  }
  if (!fresh && version < 1) return Status(ErrorCode::kCorrupted, "library: " + name + " has no schema version");
  if (!fresh && integrity == IntegrityCheck::kOnOpen) {
    // quick_check: every page and index readable and consistent (O(file size)).
    Statement check(raw, "PRAGMA quick_check");
    TS_RETURN_IF_ERROR(check.prepared("checking " + name));
    const int step = check.step();
    if (step != SQLITE_ROW) return db_error(raw, step, "checking " + name);
    const std::string verdict = check.column_text(0);
    if (verdict != "ok") return Status(ErrorCode::kCorrupted, "library: " + name + " is damaged: " + verdict);
  }
  lib->schema_ = static_cast<int>(version);
  if (access == LibraryAccess::kReadOnly) return lib;
  TS_RETURN_IF_ERROR(exec(raw, "PRAGMA journal_mode=WAL", "switching " + name + " to WAL"));
  TS_RETURN_IF_ERROR(exec(raw, "PRAGMA synchronous=FULL", "setting synchronous"));
  // Creation and migrations, one version step per transaction: a step is applied whole or not
  // at all, and a file is never left between versions.
  auto step = [&](const std::string& sql, int to, const char* what) -> Status {
    const std::string body = "BEGIN IMMEDIATE;" + sql + "PRAGMA user_version=" + std::to_string(to) + ";COMMIT;";
    if (Status s = exec(raw, body.c_str(), std::string(what) + " " + name); !s.ok()) {
      (void)exec(raw, "ROLLBACK", "rolling back");
      return s;
    }
    lib->schema_ = to;
    return Status();
  };
  if (fresh) {
    TS_RETURN_IF_ERROR(step(std::string(kSchemaV1) + "INSERT INTO meta VALUES('created_by', 'turnstyle " + version_string() +
                                "');PRAGMA application_id=" + std::to_string(kLibraryApplicationId) + ";",
                            1, "creating the library schema in"));
  }
  if (lib->schema_ < 2) TS_RETURN_IF_ERROR(step(kMigrationV2, 2, "migrating to schema version 2:"));
  if (lib->schema_ < 3) TS_RETURN_IF_ERROR(step(kMigrationV3, 3, "migrating to schema version 3:"));
  if (lib->schema_ < 4) TS_RETURN_IF_ERROR(step(kMigrationV4, 4, "migrating to schema version 4:"));
  return lib;
}

SqliteLibrary::~SqliteLibrary() { sqlite3_close_v2(db_); }

Result<std::int64_t> SqliteLibrary::find(const std::string& sha256, const FeatureOptions& options) const {
  Statement st(db_, "SELECT id FROM shapes WHERE sha256 = ?1 AND options = ?2");
  TS_RETURN_IF_ERROR(st.prepared("looking up a shape"));
  st.text(1, sha256);
  st.text(2, feature_options_key(options));
  const int rc = st.step();
  if (rc == SQLITE_ROW) return st.integer(0);
  if (rc == SQLITE_DONE) return std::int64_t{0};
  return db_error(db_, rc, "looking up a shape");
}

Result<std::int64_t> SqliteLibrary::add(const LibraryShape& shape) {
  if (shape.index_entries.empty()) return insert(shape);  // one statement: its own transaction, synced (synchronous=FULL)
  TS_ASSIGN_OR_RETURN(std::vector<std::int64_t> ids, add_all(std::span<const LibraryShape>(&shape, 1)));
  return ids.front();
}

Status SqliteLibrary::in_transaction(const std::string& what, const std::function<Status()>& body) {
  TS_RETURN_IF_ERROR(exec(db_, "BEGIN IMMEDIATE", what));
  Status s = body();
  if (s.ok()) s = exec(db_, "COMMIT", what);
  if (!s.ok()) (void)exec(db_, "ROLLBACK", "rolling back");
  return s;
}

Result<std::int64_t> SqliteLibrary::index_number(const std::string& index, bool create) {
  Statement find(db_, "SELECT number FROM indexes WHERE name = ?1");
  TS_RETURN_IF_ERROR(find.prepared("looking up index " + index));
  find.text(1, index);
  const int rc = find.step();
  if (rc == SQLITE_ROW) return find.integer(0);
  if (rc != SQLITE_DONE) return db_error(db_, rc, "looking up index " + index);
  if (!create) return std::int64_t{0};
  Statement add(db_, "INSERT INTO indexes(name) VALUES(?1)");
  TS_RETURN_IF_ERROR(add.prepared("creating index " + index));
  add.text(1, index);
  if (const int a = add.step(); a != SQLITE_DONE) return db_error(db_, a, "creating index " + index);
  return static_cast<std::int64_t>(sqlite3_last_insert_rowid(db_));
}


Result<std::vector<std::int64_t>> SqliteLibrary::add_all(std::span<const LibraryShape> shapes) {
  TS_RETURN_IF_ERROR(exec(db_, "BEGIN IMMEDIATE", "adding shapes"));
  std::vector<std::int64_t> ids;
  for (const LibraryShape& shape : shapes) {
    auto id = insert(shape);
    if (!id.ok()) {
      (void)exec(db_, "ROLLBACK", "rolling back");
      return id.status();
    }
    ids.push_back(*id);
  }
  if (Status s = exec(db_, "COMMIT", "adding shapes"); !s.ok()) {
    (void)exec(db_, "ROLLBACK", "rolling back");
    return s;
  }
  return ids;
}

Result<std::int64_t> SqliteLibrary::insert(const LibraryShape& shape) {
  TS_RETURN_IF_ERROR(check_library_shape(shape));
  Statement st(db_,
               "INSERT INTO shapes(source, sha256, style, function, options, library_version, features) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  TS_RETURN_IF_ERROR(st.prepared("adding " + shape.source));
  st.text(1, shape.source);
  st.text(2, shape.sha256);
  st.text(3, shape.style);
  st.text(4, shape.function);
  st.text(5, feature_options_key(shape.options));
  st.text(6, version_string());
  st.blob(7, stored_features(shape.features, shape.options));
  const int rc = st.step();
  if ((rc & 0xff) == SQLITE_CONSTRAINT) {
    return Status(ErrorCode::kInvalidArgument, "library: " + shape.source + " is stored already (same input and feature options)");
  }
  if (rc != SQLITE_DONE) return db_error(db_, rc, "adding " + shape.source);
  const auto id = static_cast<std::int64_t>(sqlite3_last_insert_rowid(db_));
  Statement entry_statement(db_, kInsertEntry);
  for (const auto& [index, entry] : shape.index_entries) {
    TS_ASSIGN_OR_RETURN(std::int64_t number, index_number(index, true));
    IndexEntry e = entry;
    e.id = id;
    TS_RETURN_IF_ERROR(insert_entry(db_, entry_statement, number, e, shape.style, shape.function));
  }
  return id;
}

Result<std::size_t> SqliteLibrary::remove_source(const std::string& source) {
  std::size_t removed = 0;
  TS_RETURN_IF_ERROR(in_transaction("removing " + source, [&]() -> Status {
    Statement entries(db_, "DELETE FROM index_entries WHERE id IN (SELECT id FROM shapes WHERE source = ?1)");
    TS_RETURN_IF_ERROR(entries.prepared("removing " + source));
    entries.text(1, source);
    if (const int rc = entries.step(); rc != SQLITE_DONE) return db_error(db_, rc, "removing " + source);
    Statement st(db_, "DELETE FROM shapes WHERE source = ?1");
    TS_RETURN_IF_ERROR(st.prepared("removing " + source));
    st.text(1, source);
    if (const int rc = st.step(); rc != SQLITE_DONE) return db_error(db_, rc, "removing " + source);
    removed = static_cast<std::size_t>(sqlite3_changes(db_));
    return Status();
  }));
  return removed;
}

namespace {

/// The SELECT of a scan: the filter as bound parameters (?1 = options, ?2… = functions), the
/// ids one at a time through `id = ?` (sorted, so the visit stays in id order).
std::string scan_sql(const LibraryFilter& filter) {
  std::string where = "1";
  int parameter = 2;
  auto in_list = [&](const char* column, std::size_t count) {
    where += std::string(" AND ") + column + " IN (";
    for (std::size_t i = 0; i < count; ++i) where += (i ? ", ?" : "?") + std::to_string(parameter++);
    where += ")";
  };
  if (!filter.options.empty()) where += " AND options = ?1";
  if (filter.labelled) where += " AND style <> '' AND function <> ''";
  if (!filter.functions.empty()) in_list("function", filter.functions.size());
  if (!filter.styles.empty()) in_list("style", filter.styles.size());
  if (filter.ids) where += " AND id = ?" + std::to_string(parameter);
  const std::string columns = std::string("id, source, sha256, style, function, options") + (filter.features ? ", features" : "");
  // By function or style through an index: the matching ids first (sorted), then each row by
  // id, so that the rows come in id order without SQLite sorting their blobs in a temporary
  // file. Otherwise the table in id order (NOT INDEXED: through the options index SQLite would
  // sort every row, blobs and all).
  if (!filter.functions.empty() || !filter.styles.empty()) {
    return "SELECT " + columns + " FROM shapes WHERE id IN (SELECT id FROM shapes WHERE " + where + ") ORDER BY id";
  }
  return "SELECT " + columns + " FROM shapes NOT INDEXED WHERE " + where + " ORDER BY id";
}

}  // namespace

Status SqliteLibrary::scan(const LibraryFilter& filter, const std::function<Status(LibraryShape&&)>& visit) const {
  std::vector<std::int64_t> ids;
  if (filter.ids) {
    ids = *filter.ids;
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  }
  const int id_parameter = static_cast<int>(filter.functions.size() + filter.styles.size()) + 2;
  // One read transaction, so that the visit sees one state of the library.
  TS_RETURN_IF_ERROR(exec(db_, "BEGIN", "reading the library"));
  Status result;
  {
    Statement st(db_, scan_sql(filter).c_str());
    result = st.prepared("reading the library");
    if (!filter.options.empty()) st.text(1, filter.options);
    for (std::size_t i = 0; i < filter.functions.size(); ++i) st.text(static_cast<int>(i) + 2, filter.functions[i]);
    for (std::size_t i = 0; i < filter.styles.size(); ++i) st.text(static_cast<int>(filter.functions.size() + i) + 2, filter.styles[i]);
    // Rows are read in chunks; a chunk's feature blobs are decoded on `filter.threads` workers,
    // then its rows visited in id order. A row that does not decode stops the scan there, its
    // predecessors visited — what one row at a time would do.
    constexpr std::size_t kChunk = 64;
    struct Row {
      LibraryShape shape;
      std::vector<std::uint8_t> blob;
      Status decoded;
    };
    std::vector<Row> chunk;
    std::unique_ptr<WorkerPool> pool;
    if (filter.features && worker_count(filter.threads, kChunk) > 1) pool = std::make_unique<WorkerPool>(filter.threads);
    auto decode = [](Row& row) {
      LibraryShape& s = row.shape;
      auto blob = read_stored_features(row.blob);
      if (!blob.ok()) {
        return Status(ErrorCode::kCorrupted, "library: shape " + std::to_string(s.id) + " (" + s.source + "): " + blob.status().message());
      }
      if (feature_options_key(blob->options) != s.options_key) {
        return Status(ErrorCode::kCorrupted, "library: shape " + std::to_string(s.id) + " (" + s.source +
                                                 "): its features' options differ from the options recorded beside them");
      }
      s.options = blob->options;
      s.features = std::move(blob->features);
      row.blob = {};
      return Status();
    };
    auto flush = [&]() {
      if (filter.features) {
        auto body = [&](std::size_t i) { return chunk[i].decoded = decode(chunk[i]), Status(); };
        if (pool) {
          (void)pool->run(chunk.size(), body);
        } else {
          for (std::size_t i = 0; i < chunk.size(); ++i) (void)body(i);
        }
      }
      for (Row& row : chunk) {
        if (!result.ok()) break;
        result = row.decoded.ok() ? visit(std::move(row.shape)) : row.decoded;
      }
      chunk.clear();
    };
    // Rows of one execution of the statement (all of them, or the one of an id).
    auto run = [&]() {
      while (result.ok()) {
        const int rc = st.step();
        if (rc == SQLITE_DONE) break;
        if (rc != SQLITE_ROW) {
          result = db_error(db_, rc, "reading the library");
          break;
        }
        Row& row = chunk.emplace_back();
        LibraryShape& s = row.shape;
        s.id = st.integer(0);
        s.source = st.column_text(1);
        s.sha256 = st.column_text(2);
        s.style = st.column_text(3);
        s.function = st.column_text(4);
        s.options_key = st.column_text(5);
        if (filter.features) {
          const auto bytes = st.column_blob(6);
          row.blob.assign(bytes.begin(), bytes.end());
        }
        if (chunk.size() == kChunk) flush();
      }
    };
    if (!filter.ids) {
      run();
    } else {
      for (std::size_t i = 0; i < ids.size() && result.ok(); ++i) {
        st.reset();
        st.integer_parameter(id_parameter, ids[i]);
        run();
      }
    }
    if (result.ok()) flush();
  }
  (void)exec(db_, "COMMIT", "ending the read");
  return result;
}

Status SqliteLibrary::put_blob(const std::string& name, std::span<const std::uint8_t> bytes) {
  Statement st(db_, "INSERT OR REPLACE INTO blobs(name, value) VALUES(?1, ?2)");
  TS_RETURN_IF_ERROR(st.prepared("storing " + name));
  st.text(1, name);
  st.blob(2, bytes);
  const int rc = st.step();
  if (rc != SQLITE_DONE) return db_error(db_, rc, "storing " + name);
  return Status();
}

Result<std::optional<std::vector<std::uint8_t>>> SqliteLibrary::get_blob(const std::string& name) const {
  if (schema_ < 2) return std::optional<std::vector<std::uint8_t>>();  // a version-1 file has no blobs
  Statement st(db_, "SELECT value FROM blobs WHERE name = ?1");
  TS_RETURN_IF_ERROR(st.prepared("reading " + name));
  st.text(1, name);
  const int rc = st.step();
  if (rc == SQLITE_DONE) return std::optional<std::vector<std::uint8_t>>();
  if (rc != SQLITE_ROW) return db_error(db_, rc, "reading " + name);
  const auto b = st.column_blob(0);
  return std::optional<std::vector<std::uint8_t>>(std::vector<std::uint8_t>(b.begin(), b.end()));
}

Status SqliteLibrary::put_index(const std::string& index, std::span<const std::uint8_t> space, std::span<const IndexEntry> entries) {
  return in_transaction("storing index " + index, [&]() -> Status {
    TS_ASSIGN_OR_RETURN(std::int64_t number, index_number(index, true));
    Statement clear(db_, "DELETE FROM index_entries WHERE number = ?1");
    TS_RETURN_IF_ERROR(clear.prepared("storing index " + index));
    clear.integer_parameter(1, number);
    if (const int rc = clear.step(); rc != SQLITE_DONE) return db_error(db_, rc, "storing index " + index);
    // Each entry takes its labels from its shape, which must be stored.
    Statement labels(db_, "SELECT style, function FROM shapes WHERE id = ?1");
    TS_RETURN_IF_ERROR(labels.prepared("storing index " + index));
    Statement insert(db_, kInsertEntry);
    for (const IndexEntry& e : entries) {
      labels.reset();
      labels.integer_parameter(1, e.id);
      const int rc = labels.step();
      if (rc == SQLITE_DONE) return Status(ErrorCode::kInvalidArgument, "library index " + index + ": shape " + std::to_string(e.id) + " is not stored");
      if (rc != SQLITE_ROW) return db_error(db_, rc, "storing index " + index);
      TS_RETURN_IF_ERROR(insert_entry(db_, insert, number, e, labels.column_text(0), labels.column_text(1)));
    }
    return put_blob(index, space);
  });
}

Status SqliteLibrary::scan_index(const std::string& index, std::span<const std::int32_t> lists,
                                 const std::function<Status(IndexEntry&&)>& visit) const {
  if (schema_ < 3) return Status();  // a file older than indexes has none
  TS_RETURN_IF_ERROR(exec(db_, "BEGIN", "reading index " + index));
  Status result = [&]() -> Status {
    Statement find(db_, "SELECT number FROM indexes WHERE name = ?1");
    TS_RETURN_IF_ERROR(find.prepared("reading index " + index));
    find.text(1, index);
    const int found = find.step();
    if (found == SQLITE_DONE) return Status();
    if (found != SQLITE_ROW) return db_error(db_, found, "reading index " + index);
    const std::int64_t number = find.integer(0);
    Statement st(db_, lists.empty() ? "SELECT list, id, style, function, code FROM index_entries WHERE number = ?1 ORDER BY list, id"
                                    : "SELECT list, id, style, function, code FROM index_entries WHERE number = ?1 AND list = ?2 ORDER BY id");
    TS_RETURN_IF_ERROR(st.prepared("reading index " + index));
    auto run = [&]() -> Status {
      for (;;) {
        const int rc = st.step();
        if (rc == SQLITE_DONE) return Status();
        if (rc != SQLITE_ROW) return db_error(db_, rc, "reading index " + index);
        IndexEntry e;
        e.list = static_cast<std::int32_t>(st.integer(0));
        e.id = st.integer(1);
        e.style = st.column_text(2);
        e.function = st.column_text(3);
        const auto code = st.column_blob(4);
        e.code.assign(reinterpret_cast<const std::int8_t*>(code.data()), reinterpret_cast<const std::int8_t*>(code.data()) + code.size());
        TS_RETURN_IF_ERROR(visit(std::move(e)));
      }
    };
    st.integer_parameter(1, number);
    if (lists.empty()) return run();
    for (std::int32_t list : lists) {
      st.reset();
      st.integer_parameter(2, list);
      TS_RETURN_IF_ERROR(run());
    }
    return Status();
  }();
  (void)exec(db_, "COMMIT", "ending the read");
  return result;
}

}  // namespace turnstyle::io
