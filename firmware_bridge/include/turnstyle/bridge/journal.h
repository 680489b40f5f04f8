// The scan journal: a file header ("TSJF", format 2: creation time and creator), then an
// append-only sequence of checksummed records, each a complete, verified scan payload, synced to
// disk before the scan is acknowledged (PROTOCOL.md step 4). It is also a recording: replaying it
// reprocesses the session offline. A file without the header is not a journal and is refused,
// byte for byte untouched; format 1 (records without a file header, turnstyle 0.1) is
// still read but never appended to.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/bridge/protocol.h"
#include "turnstyle/bridge/session_file.h"
#include "turnstyle/limits.h"
#include "turnstyle/status.h"

namespace turnstyle::bridge {

/// The journal format this build writes (its file header's format field).
inline constexpr std::uint32_t kJournalFormat = 2;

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
  FileHeader header;                   ///< format 1: a headerless journal of an earlier turnstyle
  std::vector<JournalRecord> records;
  std::uint64_t valid_bytes = 0;       ///< end of the header or of the last intact record
  bool torn_tail = false;
  std::uint64_t skipped_bytes = 0;     ///< damaged bytes skipped before valid_bytes
  std::vector<std::string> problems;   ///< one line per damaged stretch, naming its offset
};

/// Parses journal bytes (record sizes checked against the bytes left and Limits). Errors when
/// the bytes are not a journal: empty, no TSJF header (and no intact format-1 record at their
/// start), a damaged header or an unknown format. Damage after the header is reported in the
/// contents, not as an error.
Result<JournalContents> parse_journal(std::span<const std::uint8_t> bytes, const Limits& limits = {});
/// Reads a journal file (parse_journal's errors, with the path).
Result<JournalContents> read_journal(const std::filesystem::path& path, const Limits& limits = {});
/// The header bytes a new journal starts with.
std::vector<std::uint8_t> encode_journal_header(const FileHeader& header);
/// One record's bytes (what append writes).
std::vector<std::uint8_t> encode_journal_record(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload,
                                                const Digest* digest = nullptr);

/// A journal open for appending, by one writer at a time (LockedFile). Opening a new or empty
/// file writes the header; opening a journal recovers its intact records and cuts a torn tail
/// off. A file that is not a format-2 journal, or one another session holds, is refused and
/// left as it was.
class Journal {
 public:
  /// `creator` goes into a new file's header ("turnstyle VERSION" when empty).
  static Result<Journal> open(const std::filesystem::path& path, const Limits& limits = {}, std::string_view creator = {});

  /// Appends one record and syncs it (fdatasync) before returning. `digest`, when given, is
  /// the payload's SHA-256 already verified by the caller (saves hashing it again). On an I/O
  /// error (disk full) the partial record is cut off again, so the journal stays as it was.
  Status append(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload, const Digest* digest = nullptr);
  /// What open() found (records, a torn tail, damage).
  const JournalContents& recovered() const { return recovered_; }
  bool contains(std::uint64_t scan_id) const { return digest_of(scan_id) != nullptr; }
  /// The SHA-256 of the payload stored under `scan_id` (the first, should a format-1 journal
  /// hold two), or nullptr.
  const Digest* digest_of(std::uint64_t scan_id) const;

 private:
  explicit Journal(LockedFile file) : file_(std::move(file)) {}
  LockedFile file_;
  std::uint64_t end_ = 0;  ///< file size after the last intact record
  JournalContents recovered_;
  std::vector<std::pair<std::uint64_t, Digest>> stored_;  ///< by scan id
};

}  // namespace turnstyle::bridge
