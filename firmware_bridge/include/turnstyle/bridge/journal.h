// The scan journal: a file header ("TSJF", format 3: creation time and creator), then an
// append-only sequence of checksummed records, synced to disk before what they hold is
// acknowledged (PROTOCOL.md): scan records, each a complete, verified scan payload and the group
// it belongs to, and group-end records (the group's name and how many scans its sender put in
// it). It is also a recording: replaying it reprocesses the session offline, group decisions
// included. A file without the header is not a journal and is refused, byte for byte untouched;
// formats 1 (no file header, turnstyle 0.1) and 2 (no groups) are still read but never
// appended to.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/base/limits.h"
#include "turnstyle/base/status.h"
#include "turnstyle/bridge/protocol.h"
#include "turnstyle/bridge/session_file.h"

namespace turnstyle::bridge {

/// The journal format this build writes (its file header's format field).
inline constexpr std::uint32_t kJournalFormat = 3;

struct JournalRecord {
  std::uint64_t scan_id = 0;
  PayloadFormat format = PayloadFormat::kAuto;
  Digest sha256{};
  std::vector<std::uint8_t> payload;
  std::uint64_t file_offset = 0;
  std::uint64_t group = 0;  ///< the group the scan belongs to (0: none)
};

/// The end of a group: its id, the name its sender gave it (the set's or patient's style, may
/// be empty) and how many scans the sender put in it (its stored scans may be fewer).
struct JournalGroupEnd {
  std::uint64_t group = 0;
  std::string name;
  std::uint32_t declared_scans = 0;
  std::uint64_t file_offset = 0;
};
inline constexpr std::size_t kMaxGroupNameBytes = 255;

/// What reading a journal found: the intact records in order; damaged stretches skipped
/// (resynchronizing on the next record magic); and whether the file ended in a torn record
/// (a crash during an append), which `valid_bytes` excludes.
struct JournalContents {
  FileHeader header;                   ///< format 1: a headerless journal of an earlier turnstyle
  std::vector<JournalRecord> records;
  std::vector<JournalGroupEnd> group_ends;  ///< in file order (file_offset orders them among the records)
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
/// One scan record's bytes (what append writes): record version 1 without a group (the only
/// one of formats 1 and 2), version 2 with one.
std::vector<std::uint8_t> encode_journal_record(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload,
                                                const Digest* digest = nullptr, std::uint64_t group = 0);
/// One group-end record's bytes (the name cut to kMaxGroupNameBytes).
std::vector<std::uint8_t> encode_group_end_record(const JournalGroupEnd& end);

/// A journal open for appending, by one writer at a time (LockedFile). Opening a new or empty
/// file writes the header; opening a journal recovers its intact records and cuts a torn tail
/// off. A file that is not a format-3 journal, or one another session holds, is refused and
/// left as it was.
class Journal {
 public:
  /// `creator` goes into a new file's header ("turnstyle VERSION" when empty).
  static Result<Journal> open(const std::filesystem::path& path, const Limits& limits = {}, std::string_view creator = {});

  /// Appends one record and syncs it (fdatasync) before returning. `digest`, when given, is
  /// the payload's SHA-256 already verified by the caller (saves hashing it again). On an I/O
  /// error (disk full) the partial record is cut off again, so the journal stays as it was.
  Status append(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload, const Digest* digest = nullptr,
                std::uint64_t group = 0);
  /// Appends a group-end record and syncs it (the same failure handling as append).
  Status append_group_end(const JournalGroupEnd& end);
  /// The stored end of `group`, or nullptr while it has none.
  const JournalGroupEnd* group_end_of(std::uint64_t group) const;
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
  std::vector<JournalGroupEnd> group_ends_;               ///< stored, in order
  Status append_bytes(std::span<const std::uint8_t> record);
};

}  // namespace turnstyle::bridge
