// The files a session writes (the scan journal, a wire capture) and how the bridge keeps them
// safe: a header that names the file's kind, format, creation time and creator, so a file that
// is not ours is recognised and refused (never truncated, never appended to); one writer at a
// time through an advisory lock that names its holder; whole writes and reads of a descriptor.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "turnstyle/base/status.h"

namespace turnstyle::bridge {

/// The header that opens a session file: its 4-byte magic ("TSJF" journal, "TSWR" capture),
/// then u32 format, u64 creation time (µs since the Unix epoch), u32 n + n bytes creator
/// (UTF-8, at most kMaxCreatorBytes), CRC-32C of the bytes before it.
struct FileHeader {
  std::uint32_t format = 0;
  std::uint64_t created_unix_us = 0;
  std::string creator;  ///< e.g. "turnstyle 0.9.0 serve"
};

inline constexpr std::size_t kMaxCreatorBytes = 256;

/// A header for a file created now by `creator` ("turnstyle VERSION" when empty).
FileHeader new_file_header(std::uint32_t format, std::string_view creator);
std::vector<std::uint8_t> encode_file_header(const char (&magic)[5], const FileHeader& header);
/// The header at the start of `bytes` and its size; kParseError when the bytes are shorter
/// than the header they begin, kCorrupted on a checksum mismatch. The caller checks format.
Result<FileHeader> parse_file_header(std::span<const std::uint8_t> bytes, const char (&magic)[5], std::size_t& size);

/// A file descriptor opened read-write on a regular file and held under an exclusive advisory
/// lock (flock, so two opens conflict even within one process; plus a record lock from which a
/// refused writer learns the holder's process id). Closing releases both.
class LockedFile {
 public:
  /// Opens (creating when absent, never truncating) and locks `path`. A file another session
  /// holds is refused with kIoError naming the holding process where the system tells it.
  /// `created` reports whether this call created the file.
  static Result<LockedFile> open(const std::filesystem::path& path, std::string_view what, bool* created = nullptr);
  LockedFile(LockedFile&& other) noexcept;
  LockedFile& operator=(LockedFile&& other) noexcept;
  LockedFile(const LockedFile&) = delete;
  LockedFile& operator=(const LockedFile&) = delete;
  ~LockedFile();

  int fd() const { return fd_; }
  /// The whole file, at most max_bytes (kLimitExceeded beyond).
  Result<std::vector<std::uint8_t>> read_all(std::size_t max_bytes) const;
  /// Writes all of `bytes` at the current offset (retrying short writes and EINTR).
  Status write_all(std::span<const std::uint8_t> bytes);
  /// Cuts the file to `size` bytes when it is longer, and moves the write offset there.
  Status end_at(std::uint64_t size);
  /// fdatasync; with `directory`, the parent directory too (a new file's name is durable).
  Status sync(bool directory = false);

 private:
  LockedFile(int fd, std::filesystem::path path, std::string what) : fd_(fd), path_(std::move(path)), what_(std::move(what)) {}
  Status error(const std::string& action) const;
  int fd_ = -1;
  std::filesystem::path path_;
  std::string what_;
};

}  // namespace turnstyle::bridge
