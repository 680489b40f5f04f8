// The library store in SQLite (docs/library.md): one file, WAL journal, every shape added in
// its own transaction and synced before add() returns, a schema version checked (and
// migrated) on open, an integrity check on open, and clear errors for a file that is not a
// library — which is then left untouched.
#pragma once
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "turnstyle/base/status.h"
#include "turnstyle/store/library.h"

struct sqlite3;

namespace turnstyle::io {

/// Schema version this build writes (PRAGMA user_version).
inline constexpr int kLibrarySchemaVersion = 4;
/// PRAGMA application_id of a turnstyle library: "TSLB".
inline constexpr int kLibraryApplicationId = 0x54534C42;

enum class LibraryAccess {
  kReadOnly,   ///< the file must be a library
  kReadWrite,  ///< the file must be a library
  kCreate,     ///< a library, or a missing or empty file made into one
};

/// When a library's pages are checked.
enum class IntegrityCheck {
  kOnOpen,   ///< PRAGMA quick_check on open: every page read once (seconds for a 3 GB library)
  kOnRead,   ///< only what each read touches (SQLite's page checks, each blob's CRC): a query
             ///< that reads a few functions of a large library does not read the rest
};

class SqliteLibrary final : public LibraryStore {
 public:
  /// Opens a library. kNotFound: no such file (unless kCreate); kUnsupported: not an SQLite
  /// file, another application's database, or a newer schema; kCorrupted: damaged (the
  /// integrity check failed; with kOnRead damage is reported by the read that meets it).
  /// Nothing is written to a file that is refused.
  static Result<std::unique_ptr<SqliteLibrary>> open(const std::filesystem::path& path, LibraryAccess access,
                                                     IntegrityCheck check = IntegrityCheck::kOnOpen);
  ~SqliteLibrary() override;
  SqliteLibrary(const SqliteLibrary&) = delete;
  SqliteLibrary& operator=(const SqliteLibrary&) = delete;

  Result<std::int64_t> find(const std::string& sha256, const FeatureOptions& options) const override;
  Result<std::int64_t> add(const LibraryShape& shape) override;
  Result<std::vector<std::int64_t>> add_all(std::span<const LibraryShape> shapes) override;
  Result<std::size_t> remove_source(const std::string& source) override;
  Status scan(const LibraryFilter& filter, const std::function<Status(LibraryShape&&)>& visit) const override;
  Status put_blob(const std::string& name, std::span<const std::uint8_t> bytes) override;
  Result<std::optional<std::vector<std::uint8_t>>> get_blob(const std::string& name) const override;
  Status put_index(const std::string& index, std::span<const std::uint8_t> space, std::span<const IndexEntry> entries) override;
  Status scan_index(const std::string& index, std::span<const std::int32_t> lists, const std::function<Status(IndexEntry&&)>& visit) const override;

  const std::filesystem::path& path() const { return path_; }
  /// The file's schema version (a version-1 file opened read-only stays at 1).
  int schema_version() const { return schema_; }

 private:
  SqliteLibrary(sqlite3* db, std::filesystem::path path) : db_(db), path_(std::move(path)) {}
  /// Inserts one shape inside the caller's transaction.
  Result<std::int64_t> insert(const LibraryShape& shape);
  /// Runs `body` in one write transaction: committed when it succeeds, rolled back otherwise.
  Status in_transaction(const std::string& what, const std::function<Status()>& body);
  /// The number of index `index` in the indexes table; 0 when it has none and !create.
  Result<std::int64_t> index_number(const std::string& index, bool create);
  sqlite3* db_;
  std::filesystem::path path_;
  int schema_ = kLibrarySchemaVersion;
};

}  // namespace turnstyle::io
