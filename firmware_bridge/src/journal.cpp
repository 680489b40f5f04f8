#include "turnstyle/bridge/journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "turnstyle/base/checksum.h"

namespace turnstyle::bridge {
namespace {

constexpr std::uint8_t kMagic[4] = {'T', 'S', 'J', 'R'};       // a scan record
constexpr std::uint8_t kGroupMagic[4] = {'T', 'S', 'J', 'G'};  // a group-end record
constexpr std::uint32_t kPlainRecord = 1, kGroupedRecord = 2;  // scan record versions
constexpr std::size_t kHeaderBytes = 4 + 4 + 8 + 1 + 3 + 8 + 32;  // magic, version, id, format, pad, size, sha
constexpr std::size_t kGroupHeaderBytes = 4 + 4 + 8 + 4 + 2;      // magic, version, group, declared scans, name length

std::uint64_t get(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}

void put(std::vector<std::uint8_t>& out, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

/// The group-end record at `at`, or its problem.
bool parse_group_end(std::span<const std::uint8_t> b, std::size_t at, JournalGroupEnd& g, std::size_t& size, std::string& why) {
  if (b.size() - at < kGroupHeaderBytes + 4) return why = "incomplete header", false;
  const std::uint8_t* p = b.data() + at;
  if (get(p + 4, 4) != 1) return why = "unknown group record version", false;
  const std::size_t name_bytes = get(p + 20, 2);
  if (name_bytes > kMaxGroupNameBytes) return why = "group name over 255 bytes", false;
  if (name_bytes > b.size() - at - kGroupHeaderBytes - 4) return why = "incomplete record", false;
  size = kGroupHeaderBytes + name_bytes + 4;
  if (crc32c(std::span(p, size - 4)) != static_cast<std::uint32_t>(get(p + size - 4, 4))) return why = "checksum mismatch", false;
  g.group = get(p + 8, 8);
  g.declared_scans = static_cast<std::uint32_t>(get(p + 16, 4));
  g.name.assign(reinterpret_cast<const char*>(p + kGroupHeaderBytes), name_bytes);
  g.file_offset = at;
  return true;
}

/// The scan record at `at` (record version 1, or 2 with its group after the digest), or its problem.
bool parse_record(std::span<const std::uint8_t> b, std::size_t at, const Limits& limits, JournalRecord& r, std::size_t& size, std::string& why) {
  if (b.size() - at < kHeaderBytes + 4) return why = "incomplete header", false;
  const std::uint8_t* p = b.data() + at;
  if (std::memcmp(p, kMagic, 4) != 0) return why = "bad magic", false;
  const std::uint64_t version = get(p + 4, 4);
  if (version != kPlainRecord && version != kGroupedRecord) return why = "unknown record version", false;
  const std::size_t header = kHeaderBytes + (version == kGroupedRecord ? 8 : 0);
  const std::uint64_t length = get(p + 20, 8);
  if (length > limits.max_input_bytes) return why = "declared size over the limit", false;
  if (b.size() - at < header + 4 || length > b.size() - at - header - 4) return why = "incomplete record", false;
  size = header + static_cast<std::size_t>(length) + 4;
  if (crc32c(std::span(p, size - 4)) != static_cast<std::uint32_t>(get(p + size - 4, 4))) return why = "checksum mismatch", false;
  r.scan_id = get(p + 8, 8);
  r.format = static_cast<PayloadFormat>(p[16]);
  std::memcpy(r.sha256.data(), p + 28, 32);
  r.group = version == kGroupedRecord ? get(p + kHeaderBytes, 8) : 0;
  r.payload.assign(p + header, p + header + length);
  if (sha256(r.payload) != r.sha256) return why = "payload digest mismatch", false;
  r.file_offset = at;
  return true;
}

/// The record of either kind at `at` into `c` (size set), or its problem; group ends only from
/// format 3 on.
bool parse_entry(std::span<const std::uint8_t> b, std::size_t at, const Limits& limits, std::uint32_t format, JournalContents* c,
                 std::size_t& size, std::string& why) {
  if (format >= 3 && b.size() - at >= 4 && std::memcmp(b.data() + at, kGroupMagic, 4) == 0) {
    JournalGroupEnd g;
    if (!parse_group_end(b, at, g, size, why)) return false;
    if (c) c->group_ends.push_back(std::move(g));
    return true;
  }
  JournalRecord r;
  if (!parse_record(b, at, limits, r, size, why)) return false;
  if (format < 3 && r.group != 0) return why = "grouped record in a journal of format " + std::to_string(format), false;
  if (c) c->records.push_back(std::move(r));
  return true;
}

Status errno_status(const std::string& what) { return Status(ErrorCode::kIoError, what + ": " + std::strerror(errno)); }

/// The largest journal file read whole (64 payloads at the limit).
std::size_t max_journal_bytes(const Limits& limits) { return limits.max_input_bytes * 64; }

}  // namespace

std::vector<std::uint8_t> encode_journal_record(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload,
                                                const Digest* digest, std::uint64_t group) {
  std::vector<std::uint8_t> out(kMagic, kMagic + 4);
  put(out, group != 0 ? kGroupedRecord : kPlainRecord, 4);
  put(out, scan_id, 8);
  put(out, static_cast<std::uint8_t>(format), 1);
  put(out, 0, 3);
  put(out, payload.size(), 8);
  const Digest d = digest != nullptr ? *digest : sha256(payload);
  out.insert(out.end(), d.begin(), d.end());
  if (group != 0) put(out, group, 8);
  out.insert(out.end(), payload.begin(), payload.end());
  put(out, crc32c(out), 4);
  return out;
}

std::vector<std::uint8_t> encode_group_end_record(const JournalGroupEnd& end) {
  const std::size_t n = std::min(end.name.size(), kMaxGroupNameBytes);
  std::vector<std::uint8_t> out(kGroupMagic, kGroupMagic + 4);
  put(out, 1, 4);
  put(out, end.group, 8);
  put(out, end.declared_scans, 4);
  put(out, n, 2);
  out.insert(out.end(), end.name.begin(), end.name.begin() + static_cast<std::ptrdiff_t>(n));
  put(out, crc32c(out), 4);
  return out;
}

std::vector<std::uint8_t> encode_journal_header(const FileHeader& header) { return encode_file_header("TSJF", header); }

Result<JournalContents> parse_journal(std::span<const std::uint8_t> b, const Limits& limits) {
  JournalContents c;
  std::size_t at = 0;
  if (b.empty()) return Status(ErrorCode::kParseError, "empty file: not a turnstyle journal");
  if (b.size() >= 4 && std::memcmp(b.data(), "TSJF", 4) == 0) {
    auto header = parse_file_header(b, "TSJF", at);
    if (!header.ok()) return Status(header.status().code(), "journal " + header.status().message());
    if (header->format < 2 || header->format > kJournalFormat) {
      return Status(ErrorCode::kUnsupported, "journal format " + std::to_string(header->format) + " (this build reads 1 to 3)");
    }
    c.header = std::move(*header);
  } else {
    // Format 1 had no file header: it is one only when it starts with an intact record.
    JournalRecord first;
    std::size_t size = 0;
    std::string why;
    if (!parse_record(b, 0, limits, first, size, why)) {
      return Status(ErrorCode::kParseError, "not a turnstyle journal (no TSJF file header, nor a format-1 record at its start)");
    }
    c.header.format = 1;
  }
  c.valid_bytes = at;
  const std::uint32_t format = c.header.format;
  while (at < b.size()) {
    std::size_t size = 0;
    std::string why;
    if (parse_entry(b, at, limits, format, &c, size, why)) {
      at += size;
      c.valid_bytes = at;
      continue;
    }
    // Damage: look for the next record that parses; none means a torn tail.
    std::size_t next = at + 1;
    bool found = false;
    for (; next + 4 <= b.size(); ++next) {
      if (std::memcmp(b.data() + next, kMagic, 4) != 0 && std::memcmp(b.data() + next, kGroupMagic, 4) != 0) continue;
      std::size_t probe_size = 0;
      std::string probe_why;
      if (parse_entry(b, next, limits, format, nullptr, probe_size, probe_why)) {
        found = true;
        break;
      }
    }
    if (!found) {
      c.torn_tail = true;
      c.problems.push_back("torn record at offset " + std::to_string(at) + " (" + why + ", " + std::to_string(b.size() - at) + " bytes): skipped");
      break;
    }
    c.problems.push_back("damaged record at offset " + std::to_string(at) + " (" + why + "): " + std::to_string(next - at) + " bytes skipped");
    c.skipped_bytes += next - at;
    at = next;
  }
  return c;
}

Result<JournalContents> read_journal(const std::filesystem::path& path, const Limits& limits) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno_status("journal '" + path.string() + "'");
  std::vector<std::uint8_t> bytes;
  std::uint8_t buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      return errno_status("journal '" + path.string() + "'");
    }
    if (n == 0) break;
    if (bytes.size() + static_cast<std::size_t>(n) > max_journal_bytes(limits)) {
      ::close(fd);
      return Status(ErrorCode::kLimitExceeded, "journal '" + path.string() + "' is larger than 64 × the payload limit");
    }
    bytes.insert(bytes.end(), buffer, buffer + n);
  }
  ::close(fd);
  auto contents = parse_journal(bytes, limits);
  if (!contents.ok()) return contents.status().with_context("'" + path.string() + "'");
  return contents;
}

Result<Journal> Journal::open(const std::filesystem::path& path, const Limits& limits, std::string_view creator) {
  bool created = false;
  TS_ASSIGN_OR_RETURN(LockedFile file, LockedFile::open(path, "journal", &created));
  TS_ASSIGN_OR_RETURN(const std::vector<std::uint8_t> bytes, file.read_all(max_journal_bytes(limits)));
  Journal j(std::move(file));
  if (bytes.empty()) {
    // New (or empty): the header first, synced with the file's name, before any record.
    j.recovered_.header = new_file_header(kJournalFormat, creator);
    const std::vector<std::uint8_t> header = encode_journal_header(j.recovered_.header);
    TS_RETURN_IF_ERROR(j.file_.write_all(header));
    TS_RETURN_IF_ERROR(j.file_.sync(created));
    j.recovered_.valid_bytes = j.end_ = header.size();
    return j;
  }
  auto contents = parse_journal(bytes, limits);
  const std::string name = "journal '" + path.string() + "'";
  if (!contents.ok()) return contents.status().with_context(name + " refused, left as it is");
  if (contents->header.format != kJournalFormat) {
    const std::string what = contents->header.format == 1 ? "a format-1 journal (no file header, written by turnstyle 0.1)"
                                                          : "a format-2 journal (no groups)";
    return Status(ErrorCode::kUnsupported, name + " is " + what + ": replay reads it, but a session appends only to a format-" +
                                               std::to_string(kJournalFormat) + " journal; left as it is, choose a new file");
  }
  j.recovered_ = std::move(*contents);
  j.end_ = j.recovered_.valid_bytes;
  TS_RETURN_IF_ERROR(j.file_.end_at(j.end_));  // a torn tail (after a valid header) is cut off
  for (const JournalRecord& r : j.recovered_.records) j.stored_.emplace_back(r.scan_id, r.sha256);
  j.group_ends_ = j.recovered_.group_ends;
  std::stable_sort(j.stored_.begin(), j.stored_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return j;
}

Status Journal::append_bytes(std::span<const std::uint8_t> record) {
  if (file_.fd() < 0) return Status(ErrorCode::kIoError, "journal is not open");
  Status s = file_.write_all(record);
  if (s.ok()) s = file_.sync();
  if (!s.ok()) {
    (void)file_.end_at(end_);  // no partial record stays behind (the next append starts clean)
    return s;
  }
  end_ += record.size();
  return Status();
}

Status Journal::append(std::uint64_t scan_id, PayloadFormat format, std::span<const std::uint8_t> payload, const Digest* digest,
                       std::uint64_t group) {
  const Digest d = digest != nullptr ? *digest : sha256(payload);
  TS_RETURN_IF_ERROR(append_bytes(encode_journal_record(scan_id, format, payload, &d, group)));
  const auto at = std::upper_bound(stored_.begin(), stored_.end(), scan_id, [](std::uint64_t id, const auto& e) { return id < e.first; });
  stored_.insert(at, {scan_id, d});
  return Status();
}

Status Journal::append_group_end(const JournalGroupEnd& end) {
  if (end.group == 0) return Status(ErrorCode::kInvalidArgument, "journal: group 0 is no group");
  const std::uint64_t offset = end_;
  TS_RETURN_IF_ERROR(append_bytes(encode_group_end_record(end)));
  group_ends_.push_back(end);
  group_ends_.back().name.resize(std::min(end.name.size(), kMaxGroupNameBytes));
  group_ends_.back().file_offset = offset;
  return Status();
}

const JournalGroupEnd* Journal::group_end_of(std::uint64_t group) const {
  for (const JournalGroupEnd& g : group_ends_) {
    if (g.group == group) return &g;
  }
  return nullptr;
}

const Digest* Journal::digest_of(std::uint64_t scan_id) const {
  const auto at = std::lower_bound(stored_.begin(), stored_.end(), scan_id, [](const auto& e, std::uint64_t id) { return e.first < id; });
  return at != stored_.end() && at->first == scan_id ? &at->second : nullptr;
}

}  // namespace turnstyle::bridge
