// The scan journal: an append-only file of checksummed records, each a complete, verified
// scan payload, synced to disk before the scan is acknowledged (PROTOCOL.md step 4). It is
// also a recording: replaying it reprocesses the session offline.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/bridge/protocol.h"
#include "turnstyle/limits.h"
#include "turnstyle/status.h"

namespace turnstyle::bridge {

struct JournalRecord {
  std::uint64_t scan_id = 0;
  PayloadFormat format = PayloadFormat::kAuto;
  Digest sha256{};
  std::vector<std::uint8_t> payload;
  std::uint64_t file_offset = 0;
};

/// What reading a journal found: the intact records in order; damaged stretches skipped
/// (resynchronizing on the next record magic); and whether the file ended in a torn record
/// (a crash during an append), which `valid_bytes` excludes.
struct JournalContents {
  std::vector<JournalRecord> records;
  std::uint64_t valid_bytes = 0;       ///< end of the last intact record
  bool torn_tail = false;
  std::uint64_t skipped_bytes = 0;     ///< damaged bytes skipped before valid_bytes
  std::vector<std::string> problems;   ///< one line per damaged stretch, naming its offset
};

/// Parses journal bytes (record sizes checked against the bytes left and Limits).
JournalContents parse_journal(std::span<const std::uint8_t> bytes, const Limits& limits = {});
/// Reads a journal file; error only when it cannot be read.
Result<JournalContents> read_journal(const std::filesystem::path& path, const Limits& limits = {});
/// One record's bytes (what append writes).
std::vector<std::uint8_t> encode_journal_record(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload,
                                                const Digest* digest = nullptr);

/// A journal open for appending. Opening recovers the intact records and cuts a torn tail off.
class Journal {
 public:
  static Result<Journal> open(const std::filesystem::path& path, const Limits& limits = {});
  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&& other) noexcept;
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  ~Journal();

  /// Appends one record and syncs it (fdatasync) before returning. `digest`, when given, is
  /// the payload's SHA-256 already verified by the caller (saves hashing it again).
  Status append(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload, const Digest* digest = nullptr);
  /// What open() found (records, a torn tail, damage).
  const JournalContents& recovered() const { return recovered_; }
  bool contains(std::uint64_t scan_id) const;

 private:
  Journal() = default;
  int fd_ = -1;
  JournalContents recovered_;
  std::vector<std::uint64_t> ids_;
};

}  // namespace turnstyle::bridge
