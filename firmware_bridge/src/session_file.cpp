#include "turnstyle/bridge/session_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <utility>

#include "turnstyle/base/bytes.h"
#include "turnstyle/base/version.h"

namespace turnstyle::bridge {
namespace {

// The holder's name: besides the flock that excludes, each writer takes an open-file-description
// record lock on one byte far past any real end of file, at kPidLockBase + its process id. OFD
// locks (unlike classic POSIX ones) survive the process closing other descriptors of the file,
// and F_OFD_GETLK reports the conflicting range, so a refused writer reads the holder's id from
// the lock's offset. Where OFD locks do not exist, a classic lock reports its l_pid instead.
constexpr off_t kPidLockBase = static_cast<off_t>(std::uint64_t{1} << (sizeof(off_t) >= 8 ? 52 : 30));

void mark_holder(int fd) {
  struct flock mark {};
  mark.l_type = F_WRLCK;
  mark.l_whence = SEEK_SET;
#ifdef F_OFD_SETLK
  mark.l_start = kPidLockBase + ::getpid();
  mark.l_len = 1;
  (void)::fcntl(fd, F_OFD_SETLK, &mark);
#else
  (void)::fcntl(fd, F_SETLK, &mark);
#endif
}

/// "process 1234 (turnstyle)" for the writer holding fd's file, "" when the system does not say.
std::string lock_holder(int fd) {
  struct flock probe {};
  probe.l_type = F_WRLCK;
  probe.l_whence = SEEK_SET;
  long pid = 0;
#ifdef F_OFD_GETLK
  probe.l_start = kPidLockBase;
  if (::fcntl(fd, F_OFD_GETLK, &probe) == 0 && probe.l_type != F_UNLCK) pid = static_cast<long>(probe.l_start - kPidLockBase);
#else
  if (::fcntl(fd, F_GETLK, &probe) == 0 && probe.l_type != F_UNLCK) pid = probe.l_pid;
#endif
  if (pid <= 0) return "";
  if (pid == ::getpid()) return "this process";
  std::string name;
  std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
  std::getline(comm, name);
  return "process " + std::to_string(pid) + (name.empty() ? "" : " (" + name + ")");
}

}  // namespace

FileHeader new_file_header(std::uint32_t format, std::string_view creator) {
  FileHeader h;
  h.format = format;
  h.created_unix_us = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  h.creator = creator.empty() ? std::string("turnstyle ") + version_string() : std::string(creator);
  if (h.creator.size() > kMaxCreatorBytes) h.creator.resize(kMaxCreatorBytes);
  return h;
}

std::vector<std::uint8_t> encode_file_header(const char (&magic)[5], const FileHeader& header) {
  ByteWriter w;
  w.magic(magic);
  w.u32(header.format);
  w.u64(header.created_unix_us);
  w.string(header.creator.size() > kMaxCreatorBytes ? header.creator.substr(0, kMaxCreatorBytes) : header.creator);
  w.crc();
  return w.take();
}

Result<FileHeader> parse_file_header(std::span<const std::uint8_t> bytes, const char (&magic)[5], std::size_t& size) {
  ByteReader r(bytes, "file header");
  FileHeader h;
  TS_RETURN_IF_ERROR(r.magic(magic));
  TS_ASSIGN_OR_RETURN(h.format, r.u32("format"));
  TS_ASSIGN_OR_RETURN(h.created_unix_us, r.u64("creation time"));
  TS_ASSIGN_OR_RETURN(h.creator, r.string("creator", kMaxCreatorBytes));
  size = r.position() + 4;
  if (bytes.size() < size) return Status(ErrorCode::kParseError, "file header truncated (no checksum)");
  ByteReader whole(bytes.first(size), "file header");
  TS_RETURN_IF_ERROR(whole.verify_crc());
  return h;
}

Result<LockedFile> LockedFile::open(const std::filesystem::path& path, std::string_view what, bool* created) {
  const std::string name = std::string(what) + " '" + path.string() + "'";
  bool made = false;
  int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd >= 0) {
    made = true;
  } else if (errno == EEXIST) {
    fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);  // never O_TRUNC: the file may not be ours
  }
  if (fd < 0) return Status(ErrorCode::kIoError, name + ": " + std::strerror(errno));
  LockedFile file(fd, path, name);
  struct stat st {};
  if (::fstat(fd, &st) != 0) return file.error("stat");
  if (!S_ISREG(st.st_mode)) return Status(ErrorCode::kIoError, name + " is not a regular file");
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK) return file.error("lock");
    const std::string holder = lock_holder(fd);
    return Status(ErrorCode::kIoError, name + " is open for writing by another session (" +
                                           (holder.empty() ? std::string("its process unknown") : holder) + "); one writer at a time");
  }
  mark_holder(fd);
  if (created) *created = made;
  return file;
}

LockedFile::LockedFile(LockedFile&& o) noexcept : fd_(std::exchange(o.fd_, -1)), path_(std::move(o.path_)), what_(std::move(o.what_)) {}

LockedFile& LockedFile::operator=(LockedFile&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(o.fd_, -1);
    path_ = std::move(o.path_);
    what_ = std::move(o.what_);
  }
  return *this;
}

LockedFile::~LockedFile() {
  if (fd_ >= 0) ::close(fd_);
}

Status LockedFile::error(const std::string& action) const {
  return Status(ErrorCode::kIoError, what_ + ": " + action + ": " + std::strerror(errno));
}

Result<std::vector<std::uint8_t>> LockedFile::read_all(std::size_t max_bytes) const {
  std::vector<std::uint8_t> bytes;
  std::uint8_t buffer[1 << 16];
  off_t at = 0;
  while (true) {
    const ssize_t n = ::pread(fd_, buffer, sizeof buffer, at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return error("read");
    if (n == 0) return bytes;
    if (bytes.size() + static_cast<std::size_t>(n) > max_bytes) {
      return Status(ErrorCode::kLimitExceeded, what_ + " is larger than " + std::to_string(max_bytes) + " bytes");
    }
    bytes.insert(bytes.end(), buffer, buffer + n);
    at += n;
  }
}

Status LockedFile::write_all(std::span<const std::uint8_t> bytes) {
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return error("write");
    written += static_cast<std::size_t>(n);
  }
  return Status();
}

Status LockedFile::end_at(std::uint64_t size) {
  struct stat st {};
  if (::fstat(fd_, &st) != 0) return error("stat");
  if (static_cast<std::uint64_t>(st.st_size) > size && ::ftruncate(fd_, static_cast<off_t>(size)) != 0) return error("truncate");
  if (::lseek(fd_, static_cast<off_t>(size), SEEK_SET) < 0) return error("seek");
  return Status();
}

Status LockedFile::sync(bool directory) {
  if (::fdatasync(fd_) != 0) return error("sync");
  if (!directory) return Status();
  const std::filesystem::path parent = path_.has_parent_path() ? path_.parent_path() : std::filesystem::path(".");
  const int dir = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir < 0) return error("open its directory");
  const int rc = ::fsync(dir);
  ::close(dir);
  return rc == 0 ? Status() : error("sync its directory");
}

}  // namespace turnstyle::bridge
