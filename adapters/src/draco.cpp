#include "turnstyle/io/draco.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <mutex>
#include <new>
#include <string>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>

#if defined(__unix__) || defined(__APPLE__)
#define TURNSTYLE_HAVE_FORK 1
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#endif

// Sanitizer runtimes reserve terabytes of shadow address space and die (or hang) when an
// address-space limit bites inside them; there the RSS watchdog alone bounds the worker.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TURNSTYLE_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define TURNSTYLE_SANITIZED 1
#endif
#endif

namespace turnstyle::io {
namespace {

/// The decode itself, in whatever process runs it. Catches everything Draco may throw.
Result<DracoMesh> decode_here(std::span<const std::uint8_t> bytes, const Limits& limits, int position_id) noexcept {
  try {
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
    if (!type.ok()) return Status(ErrorCode::kParseError, std::string("Draco: ") + type.status().error_msg());
    if (type.value() == draco::POINT_CLOUD) {
      return Status(ErrorCode::kUnsupported, "Draco: the bitstream is a point cloud (no faces), not a mesh");
    }
    if (type.value() != draco::TRIANGULAR_MESH) return Status(ErrorCode::kUnsupported, "Draco: unknown geometry type");
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) return Status(ErrorCode::kParseError, std::string("Draco: ") + decoded.status().error_msg());
    const draco::Mesh& dm = *decoded.value();
    const draco::PointAttribute* pos =
        position_id >= 0 ? dm.GetAttributeByUniqueId(static_cast<std::uint32_t>(position_id))
                         : dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (pos == nullptr) return Status(ErrorCode::kParseError, "Draco: mesh has no POSITION attribute");
    if (pos->num_components() != 3) return Status(ErrorCode::kParseError, "Draco: POSITION does not have 3 components");
    TS_RETURN_IF_ERROR(check_limit("Draco position count", pos->size(), limits.max_vertices));
    TS_RETURN_IF_ERROR(check_limit("Draco face count", dm.num_faces(), limits.max_faces));
    DracoMesh out;
    out.points = dm.num_points();
    out.mesh.positions.resize(static_cast<Eigen::Index>(pos->size()), 3);
    for (std::size_t i = 0; i < pos->size(); ++i) {
      float v[3];
      if (!pos->ConvertValue<float>(draco::AttributeValueIndex(static_cast<std::uint32_t>(i)), 3, v)) {
        return Status(ErrorCode::kParseError, "Draco: cannot convert POSITION value " + std::to_string(i));
      }
      for (int d = 0; d < 3; ++d) out.mesh.positions(static_cast<Eigen::Index>(i), d) = v[d];
    }
    out.mesh.triangles.resize(dm.num_faces(), 3);
    for (draco::FaceIndex f(0); f < dm.num_faces(); ++f) {
      const auto& face = dm.face(f);
      for (int k = 0; k < 3; ++k) {
        if (face[k].value() >= dm.num_points()) return Status(ErrorCode::kParseError, "Draco: face index out of range");
        out.mesh.triangles(f.value(), k) = static_cast<std::int32_t>(pos->mapped_index(face[k]).value());
      }
    }
    return out;
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "Draco: decoder ran out of its memory bound");
  } catch (const std::exception& e) {
    return Status(ErrorCode::kParseError, std::string("Draco: decoder threw: ") + e.what());
  } catch (...) {
    return Status(ErrorCode::kParseError, "Draco: decoder threw an unknown exception");
  }
}

#if TURNSTYLE_HAVE_FORK
// Worker protocol on the pipe: a fixed header, the message, positions as float32 triples,
// triangles as int32 triples.
struct WireHeader {
  std::uint64_t magic;
  std::int64_t code;
  std::uint64_t message_bytes;
  std::uint64_t values;
  std::uint64_t faces;
  std::int64_t points;
  std::uint64_t grown;  ///< kept worker: how far its resident set grew in the decode (0: unknown)
};
constexpr std::uint64_t kWireMagic = 0x5453'4452'4357'4b32ULL;  // "TSDRCWK2"
/// A kept worker's request: this header, then `bytes` bytes of Draco bitstream.
struct WireRequest {
  std::uint64_t magic;
  std::uint64_t bytes;
  std::int64_t position_id;
  Limits limits;
};
constexpr std::uint64_t kRequestMagic = 0x5453'4452'4352'5131ULL;  // "TSDRCRQ1"

bool write_all(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

/// Resident bytes of process `pid` (0 = self), from /proc; 0 when unknown.
std::size_t resident_bytes(pid_t pid) {
  const std::string path = pid ? "/proc/" + std::to_string(pid) + "/statm" : "/proc/self/statm";
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return 0;
  unsigned long size = 0, resident = 0;
  const int got = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  return got == 2 ? resident * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)) : 0;
}

/// Watches the worker: false once its resident memory has grown past the bound. Reads it at
/// most every 5 ms (a read per pipe chunk cost a /proc read per 64 KB of answer).
struct Watchdog {
  pid_t pid;
  std::size_t base;   // resident bytes shared with the parent at fork time
  std::size_t bound;
  bool exceeded = false;
  std::chrono::steady_clock::time_point next_look{};
  bool ok() {
    const auto now = std::chrono::steady_clock::now();
    if (exceeded || now < next_look) return !exceeded;
    next_look = now + std::chrono::milliseconds(5);
    const std::size_t rss = resident_bytes(pid);
    if (rss > base && rss - base > bound) exceeded = true;
    return !exceeded;
  }
};

/// Reads exactly n bytes before `deadline`, checking the watchdog every 5 ms; false on EOF,
/// error, timeout (timed_out set) or a tripped watchdog.
bool read_all(int fd, void* data, std::size_t n, std::chrono::steady_clock::time_point deadline, bool& timed_out,
              Watchdog& watchdog) {
  auto* p = static_cast<std::uint8_t*>(data);
  while (n > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      return false;
    }
    if (!watchdog.ok()) return false;
    pollfd pfd{fd, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(std::min<long long>(left.count(), 5)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) return false;
    if (ready == 0) continue;
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

#if !defined(TURNSTYLE_SANITIZED)
std::size_t current_address_space() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long pages = 0;
  const int got = std::fscanf(f, "%lu", &pages);
  std::fclose(f);
  return got == 1 ? pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)) : 0;
}
#endif

/// A decode's answer on the worker's pipe: the header (with `grown`), then the message or the
/// positions as float32 and the triangles as int32 triples. False when the pipe failed.
bool write_answer(int fd, const Result<DracoMesh>& r, std::uint64_t grown) {
  WireHeader h{kWireMagic, 0, 0, 0, 0, 0, grown};
  std::string message;
  if (!r.ok()) {
    h.code = static_cast<std::int64_t>(r.status().code());
    message = r.status().message().substr(0, 1024);
    h.message_bytes = message.size();
  } else {
    h.values = static_cast<std::uint64_t>(r->mesh.num_vertices());
    h.faces = static_cast<std::uint64_t>(r->mesh.num_faces());
    h.points = r->points;
  }
  if (!write_all(fd, &h, sizeof h) || !write_all(fd, message.data(), message.size())) return false;
  if (!r.ok()) return true;
  std::vector<float> xyz(3 * h.values);
  for (std::size_t i = 0; i < h.values; ++i) {
    for (int d = 0; d < 3; ++d) xyz[3 * i + d] = static_cast<float>(r->mesh.positions(static_cast<Eigen::Index>(i), d));
  }
  std::vector<std::int32_t> tri(3 * h.faces);
  for (std::size_t f = 0; f < h.faces; ++f) {
    for (int k = 0; k < 3; ++k) tri[3 * f + k] = r->mesh.triangles(static_cast<Eigen::Index>(f), k);
  }
  return write_all(fd, xyz.data(), xyz.size() * sizeof(float)) && write_all(fd, tri.data(), tri.size() * 4);
}

/// Reads a worker's answer (write_answer) before `deadline`; `answered` when it arrived whole,
/// `grown` its header's. Counts beyond `limits` are refused.
Result<DracoMesh> read_answer(int fd, const Limits& limits, std::chrono::steady_clock::time_point deadline, bool& timed_out,
                              Watchdog& watchdog, bool& answered, std::uint64_t& grown) {
  answered = false;
  WireHeader h{};
  if (!read_all(fd, &h, sizeof h, deadline, timed_out, watchdog) || h.magic != kWireMagic) {
    return Status(ErrorCode::kInternal, "Draco: worker gave no answer");
  }
  grown = h.grown;
  if (h.code != 0) {
    std::string message(std::min<std::uint64_t>(h.message_bytes, 1024), '\0');
    answered = read_all(fd, message.data(), message.size(), deadline, timed_out, watchdog);
    return Status(static_cast<ErrorCode>(std::clamp<std::int64_t>(h.code, 1, 13)), message);
  }
  if (h.values > limits.max_vertices || h.faces > limits.max_faces) {
    return Status(ErrorCode::kLimitExceeded, "Draco: worker reported counts beyond Limits");
  }
  DracoMesh out;
  out.points = h.points;
  std::vector<float> xyz(3 * h.values);
  std::vector<std::int32_t> tri(3 * h.faces);
  if (!read_all(fd, xyz.data(), xyz.size() * sizeof(float), deadline, timed_out, watchdog) ||
      !read_all(fd, tri.data(), tri.size() * 4, deadline, timed_out, watchdog)) {
    return Status(ErrorCode::kInternal, "Draco: worker gave no answer");
  }
  out.mesh.positions.resize(static_cast<Eigen::Index>(h.values), 3);
  out.mesh.triangles.resize(static_cast<Eigen::Index>(h.faces), 3);
  for (std::size_t i = 0; i < h.values; ++i) {
    for (int d = 0; d < 3; ++d) out.mesh.positions(static_cast<Eigen::Index>(i), d) = xyz[3 * i + d];
  }
  for (std::size_t f = 0; f < h.faces; ++f) {
    for (int k = 0; k < 3; ++k) out.mesh.triangles(static_cast<Eigen::Index>(f), k) = tri[3 * f + k];
  }
  answered = true;
  return out;
}

[[noreturn]] void worker_main(int fd, std::span<const std::uint8_t> bytes, const Limits& limits, int position_id,
                              std::size_t memory_bound) {
  ::signal(SIGPIPE, SIG_IGN);
#if !defined(TURNSTYLE_SANITIZED)
  const std::size_t base = current_address_space();
  rlimit lim{};
  if (base > 0 && ::getrlimit(RLIMIT_AS, &lim) == 0) {
    const rlim_t want = static_cast<rlim_t>(base + memory_bound);
    lim.rlim_cur = std::min<rlim_t>(want, lim.rlim_max);
    ::setrlimit(RLIMIT_AS, &lim);
  }
#else
  (void)memory_bound;
#endif
  const bool ok = write_answer(fd, decode_here(bytes, limits, position_id), 0);
  // _exit inside the scope: nothing is freed after the answer is out (the parent may have
  // forked us while another of its threads held an allocator lock; see wait_bounded).
  ::_exit(ok ? 0 : 3);
}

/// Whether a forked child may allocate. glibc's fork takes its malloc locks around the fork,
/// so it may; GCC 12's sanitizer allocator does not, so a sanitized build forks only while
/// the process has a single thread and decodes in process otherwise.
bool fork_is_safe() {
#if defined(TURNSTYLE_SANITIZED)
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return false;
  char line[256];
  long threads = 0;
  while (std::fgets(line, sizeof line, f)) {
    if (std::sscanf(line, "Threads: %ld", &threads) == 1) break;
  }
  std::fclose(f);
  return threads == 1;
#else
  return true;
#endif
}

/// Reaps the worker, waiting at most until `deadline`; a worker still alive then is killed
/// (it has answered or timed out already, so nothing is lost). Never blocks without bound:
/// a child forked from a multi-threaded parent can hang on a lock it inherited held.
void wait_bounded(pid_t pid, std::chrono::steady_clock::time_point deadline, int& wstatus, rusage& usage) {
  // Pauses from 20 µs doubling to 1 ms: a worker that has answered is gone within tens of µs.
  for (useconds_t pause = 20;; pause = std::min<useconds_t>(2 * pause, 1000)) {
    const pid_t got = ::wait4(pid, &wstatus, WNOHANG, &usage);
    if (got == pid) return;
    if (got < 0 && errno != EINTR) return;
    if (std::chrono::steady_clock::now() >= deadline) break;
    ::usleep(pause);
  }
  ::kill(pid, SIGKILL);
  while (::wait4(pid, &wstatus, 0, &usage) < 0 && errno == EINTR) {
  }
}

Result<DracoMesh> decode_in_worker(std::span<const std::uint8_t> bytes, const Limits& limits, int position_id) {
  int fds[2];
  if (::pipe(fds) != 0) return Status(ErrorCode::kIoError, "Draco: cannot create a pipe for the decoder worker");
  const std::size_t bound = draco_memory_bound(bytes.size(), limits);
  const std::size_t base_rss = resident_bytes(0);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return Status(ErrorCode::kIoError, "Draco: cannot fork the decoder worker");
  }
  if (pid == 0) {
    ::close(fds[0]);
    worker_main(fds[1], bytes, limits, position_id, bound);
  }
  ::close(fds[1]);
  const int fd = fds[0];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(limits.decode_timeout_ms);
  bool timed_out = false;
  Watchdog watchdog{pid, base_rss, bound};
  bool answered = false;  // a full answer arrived (then a late exit or our kill loses nothing)
  std::uint64_t grown = 0;
  Result<DracoMesh> result = read_answer(fd, limits, deadline, timed_out, watchdog, answered, grown);
  ::close(fd);
  if (timed_out || watchdog.exceeded) ::kill(pid, SIGKILL);
  int wstatus = 0;
  rusage usage{};
  // A worker that answered gets a short grace to exit; one that did not was killed above.
  const auto reap_by = std::min(deadline, std::chrono::steady_clock::now() + std::chrono::seconds(2));
  wait_bounded(pid, reap_by, wstatus, usage);
  // The peak, not just the samples the watchdog saw: a decode that finished over its bound
  // is refused too, so the bound does not depend on timing.
  const std::size_t peak = static_cast<std::size_t>(usage.ru_maxrss) * 1024;
  if (watchdog.exceeded || (peak > base_rss && peak - base_rss > bound)) {
    return Status(ErrorCode::kLimitExceeded,
                  "Draco: decode exceeded its memory bound of " + std::to_string(bound >> 20) + " MiB");
  }
  if (timed_out) {
    return Status(ErrorCode::kTimeout,
                  "Draco: decode exceeded its deadline of " + std::to_string(limits.decode_timeout_ms) + " ms");
  }
  if (WIFSIGNALED(wstatus) && !answered) {
    return Status(ErrorCode::kLimitExceeded,
                  "Draco: decoder worker died with signal " + std::to_string(WTERMSIG(wstatus)) +
                      " (hostile input or memory bound of " + std::to_string(bound >> 20) + " MiB exceeded)");
  }
  return result;
}

/// Writes n bytes to a socket before `deadline` (without SIGPIPE); false on error, a closed
/// peer or timeout (timed_out set).
bool send_all(int fd, const void* data, std::size_t n, std::chrono::steady_clock::time_point deadline, bool& timed_out) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (n > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      return false;
    }
    pollfd pfd{fd, POLLOUT, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(std::min<long long>(left.count(), 100)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) return false;
    if (ready == 0) continue;
    const ssize_t w = ::send(fd, p, n, MSG_NOSIGNAL);
    if (w < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

/// Reads exactly n bytes, blocking; false on EOF or error.
bool receive_all(int fd, void* data, std::size_t n) {
  auto* p = static_cast<std::uint8_t*>(data);
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

/// The peak resident set since the last reset_peak (VmHWM), in bytes; 0 when unknown.
std::size_t peak_resident() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  unsigned long kb = 0;
  bool found = false;
  while (!found && std::fgets(line, sizeof line, f)) found = std::sscanf(line, "VmHWM: %lu kB", &kb) == 1;
  std::fclose(f);
  return found ? static_cast<std::size_t>(kb) * 1024 : 0;
}

/// Resets VmHWM to the current resident set (Linux: "5" to clear_refs); false when it cannot.
bool reset_peak() {
  const int fd = ::open("/proc/self/clear_refs", O_WRONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::write(fd, "5", 1) == 1;
  ::close(fd);
  return ok;
}

/// Every descriptor but `keep` closed: a kept worker must not hold the session's files,
/// sockets or device open after the session closes them.
void close_other_descriptors(int keep) {
#if defined(__linux__) && defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 34))
  if ((keep == 0 || ::close_range(0, static_cast<unsigned>(keep) - 1, 0) == 0) && ::close_range(static_cast<unsigned>(keep) + 1, ~0U, 0) == 0) {
    return;
  }
#endif
  long most = ::sysconf(_SC_OPEN_MAX);
  if (most < 0 || most > 65536) most = 65536;
  for (int fd = 0; fd < most; ++fd) {
    if (fd != keep) ::close(fd);
  }
}

/// The free heap a kept worker holds between decodes, at most: beyond it the free pages go
/// back to the system before the next decode. A decode that reuses held pages does not grow
/// the worker's address space or resident set, so it may use up to this much beyond its bound;
/// trimming every time would make each decode fault its pages in again (~50 ms of a 100k-vertex
/// scan on a host with costly page faults, docs/benchmarks.md).
constexpr std::size_t kKeptFreeHeap = std::size_t{32} << 20;

/// Returns the free heap's pages to the system when the worker, between decodes, holds more
/// than kKeptFreeHeap resident beyond `base` (its resident bytes when it started; glibc,
/// elsewhere a no-op). Resident bytes, not the allocator's free total: the parent's heap at fork
/// time stays free in the worker's books after its pages were given back, and counting it made
/// every decode trim (~35 ms on a 100k-vertex scan).
void release_free_memory(std::size_t base) {
#if defined(__GLIBC__)
  if (resident_bytes(0) > base + kKeptFreeHeap) ::malloc_trim(0);
#else
  (void)base;
#endif
}

/// The kept worker: answers requests on `fd` until it closes. Each decode under RLIMIT_AS of
/// its address space then + draco_memory_bound, reporting how far its resident set grew; the
/// free heap it holds is at most kKeptFreeHeap (the parent's at fork time is released first).
[[noreturn]] void kept_worker_main(int fd) {
  ::signal(SIGPIPE, SIG_IGN);
  ::signal(SIGINT, SIG_IGN);  // a terminal's Ctrl-C is the session's to handle
  close_other_descriptors(fd);
#if defined(__GLIBC__)
  ::malloc_trim(0);  // the parent's free heap is not this worker's to reuse
  // Its own thresholds, whatever the parent chose (bridge/freed_memory.h): blocks beyond
  // kKeptFreeHeap are mapped on their own and a free heap top beyond it is trimmed.
  ::mallopt(M_MMAP_THRESHOLD, static_cast<int>(kKeptFreeHeap));
  ::mallopt(M_TRIM_THRESHOLD, static_cast<int>(kKeptFreeHeap));
#endif
  const std::size_t started_resident = resident_bytes(0);
#if !defined(TURNSTYLE_SANITIZED)
  rlimit open{};
  const bool limited = ::getrlimit(RLIMIT_AS, &open) == 0;
#endif
  for (;;) {
    WireRequest request{};
    if (!receive_all(fd, &request, sizeof request) || request.magic != kRequestMagic) ::_exit(0);
    if (request.bytes > request.limits.max_input_bytes) ::_exit(4);
    std::vector<std::uint8_t> bytes(request.bytes);
    if (!receive_all(fd, bytes.data(), bytes.size())) ::_exit(0);
    const std::size_t bound = draco_memory_bound(bytes.size(), request.limits);
    release_free_memory(started_resident);  // before the bound is set: trimming shrinks the address space
#if !defined(TURNSTYLE_SANITIZED)
    const std::size_t base = current_address_space();
    if (limited && base > 0) {
      rlimit lim = open;
      lim.rlim_cur = std::min<rlim_t>(static_cast<rlim_t>(base + bound), open.rlim_max);
      ::setrlimit(RLIMIT_AS, &lim);
    }
#else
    (void)bound;
#endif
    const bool measured = reset_peak();
    const std::size_t before = resident_bytes(0);
    Result<DracoMesh> r = decode_here(bytes, request.limits, static_cast<int>(request.position_id));
    const std::size_t peak = measured ? peak_resident() : 0;
#if !defined(TURNSTYLE_SANITIZED)
    if (limited) ::setrlimit(RLIMIT_AS, &open);
#endif
    const std::uint64_t grown = peak > before ? peak - before : 0;
    if (!write_answer(fd, r, grown)) ::_exit(3);
  }
}
#endif

}  // namespace

struct DracoWorker::State {
  std::mutex mutex;
#if TURNSTYLE_HAVE_FORK
  pid_t pid = -1;
  int fd = -1;
  int wstatus = 0;  // of the last worker ended
#endif
  std::size_t started = 0;

#if TURNSTYLE_HAVE_FORK
  Status start() {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      return Status(ErrorCode::kIoError, "Draco: cannot create a socket for the decoder worker");
    }
    const pid_t child = ::fork();
    if (child < 0) {
      ::close(sv[0]);
      ::close(sv[1]);
      return Status(ErrorCode::kIoError, "Draco: cannot fork the decoder worker");
    }
    if (child == 0) kept_worker_main(sv[1]);
    ::close(sv[1]);
    pid = child;
    fd = sv[0];
    ++started;
    return Status();
  }
  /// Ends the worker (closing its socket, then SIGKILL) and reaps it.
  void stop() {
    if (pid < 0) return;
    ::close(fd);
    ::kill(pid, SIGKILL);
    rusage usage{};
    wait_bounded(pid, std::chrono::steady_clock::now() + std::chrono::seconds(2), wstatus, usage);
    pid = -1;
    fd = -1;
  }
#endif
};

DracoWorker::DracoWorker() : state_(std::make_unique<State>()) {}

DracoWorker::~DracoWorker() {
#if TURNSTYLE_HAVE_FORK
  const std::lock_guard<std::mutex> lock(state_->mutex);
  state_->stop();
#endif
}

Status DracoWorker::start() {
#if TURNSTYLE_HAVE_FORK
  if (!fork_is_safe()) return Status();  // decodes run in process then
  const std::lock_guard<std::mutex> lock(state_->mutex);
  if (state_->pid < 0) return state_->start();
#endif
  return Status();
}

std::size_t DracoWorker::started() const {
  const std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->started;
}

Result<DracoMesh> DracoWorker::decode(std::span<const std::uint8_t> bytes, const Limits& limits, int position_attribute_id) {
  TS_RETURN_IF_ERROR(check_limit("Draco input bytes", bytes.size(), limits.max_input_bytes));
#if TURNSTYLE_HAVE_FORK
  if (!fork_is_safe()) return decode_here(bytes, limits, position_attribute_id);
  const std::lock_guard<std::mutex> lock(state_->mutex);
  State& s = *state_;
  if (s.pid < 0) TS_RETURN_IF_ERROR(s.start());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(limits.decode_timeout_ms);
  const std::size_t bound = draco_memory_bound(bytes.size(), limits);
  bool timed_out = false, answered = false;
  std::uint64_t grown = 0;
  Watchdog watchdog{s.pid, resident_bytes(s.pid), bound};
  const WireRequest request{kRequestMagic, bytes.size(), position_attribute_id, limits};
  Result<DracoMesh> result = Status(ErrorCode::kInternal, "Draco: worker gave no answer");
  if (send_all(s.fd, &request, sizeof request, deadline, timed_out) && send_all(s.fd, bytes.data(), bytes.size(), deadline, timed_out)) {
    result = read_answer(s.fd, limits, deadline, timed_out, watchdog, answered, grown);
  }
  const bool exceeded = watchdog.exceeded || grown > bound;
  if (answered && result.ok() && !exceeded) return result;
  s.stop();  // whatever went wrong, the next decode gets a fresh worker
  if (exceeded) {
    return Status(ErrorCode::kLimitExceeded, "Draco: decode exceeded its memory bound of " + std::to_string(bound >> 20) + " MiB");
  }
  if (timed_out) {
    return Status(ErrorCode::kTimeout, "Draco: decode exceeded its deadline of " + std::to_string(limits.decode_timeout_ms) + " ms");
  }
  if (!answered && WIFSIGNALED(s.wstatus) && WTERMSIG(s.wstatus) != SIGKILL) {
    return Status(ErrorCode::kLimitExceeded, "Draco: decoder worker died with signal " + std::to_string(WTERMSIG(s.wstatus)) +
                                                 " (hostile input or memory bound of " + std::to_string(bound >> 20) + " MiB exceeded)");
  }
  if (!answered) {
    return Status(ErrorCode::kLimitExceeded, "Draco: decoder worker ended without an answer (hostile input or memory bound of " +
                                                 std::to_string(bound >> 20) + " MiB exceeded)");
  }
  return result;
#else
  (void)state_;
  return decode_here(bytes, limits, position_attribute_id);
#endif
}

std::size_t draco_memory_bound(std::size_t input_bytes, const Limits& limits) {
  const std::size_t base = std::size_t{96} << 20;
  const std::size_t per_byte = 256;
  const std::size_t scaled = input_bytes > (SIZE_MAX - base) / per_byte ? SIZE_MAX : base + per_byte * input_bytes;
  return std::min(scaled, limits.max_decode_memory_bytes);
}

Result<DracoMesh> decode_draco(std::span<const std::uint8_t> bytes, const ReadOptions& options, int position_attribute_id) {
  TS_RETURN_IF_ERROR(check_limit("Draco input bytes", bytes.size(), options.limits.max_input_bytes));
  if (bytes.size() < 5 || std::memcmp(bytes.data(), "DRACO", 5) != 0) {
    return Status(ErrorCode::kParseError, "Draco: missing 'DRACO' magic");
  }
#if TURNSTYLE_HAVE_FORK
  if (options.draco_isolation == DracoIsolation::kWorkerProcess && options.draco_worker != nullptr) {
    return options.draco_worker->decode(bytes, options.limits, position_attribute_id);
  }
  if (options.draco_isolation == DracoIsolation::kWorkerProcess && fork_is_safe()) {
    return decode_in_worker(bytes, options.limits, position_attribute_id);
  }
#endif
  return decode_here(bytes, options.limits, position_attribute_id);
}

Result<ImportedMesh> read_draco(std::span<const std::uint8_t> bytes, const ReadOptions& options) {
  TS_ASSIGN_OR_RETURN(DracoMesh d, decode_draco(bytes, options));
  ImportedMesh out;
  out.mesh = std::move(d.mesh);
  out.report.format = MeshFormat::kDraco;
  out.report.source_points = d.points;
  return out;
}

Result<std::vector<std::uint8_t>> encode_draco(const Mesh& mesh, const WriteOptions& options) {
  TS_RETURN_IF_ERROR(check_mesh(mesh));
  if (options.draco_position_bits < 1 || options.draco_position_bits > 30) {
    return Status(ErrorCode::kInvalidArgument, "Draco: position quantization must be 1…30 bits");
  }
  try {
    draco::Mesh dm;
    const auto n = static_cast<std::uint32_t>(mesh.num_vertices());
    dm.set_num_points(n);
    draco::GeometryAttribute ga;
    ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
    const int att_id = dm.AddAttribute(ga, true, n);
    draco::PointAttribute* att = dm.attribute(att_id);
    for (std::uint32_t i = 0; i < n; ++i) {
      const float v[3] = {static_cast<float>(mesh.positions(i, 0)), static_cast<float>(mesh.positions(i, 1)),
                          static_cast<float>(mesh.positions(i, 2))};
      att->SetAttributeValue(draco::AttributeValueIndex(i), v);
    }
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      dm.AddFace({draco::PointIndex(static_cast<std::uint32_t>(mesh.triangles(f, 0))),
                  draco::PointIndex(static_cast<std::uint32_t>(mesh.triangles(f, 1))),
                  draco::PointIndex(static_cast<std::uint32_t>(mesh.triangles(f, 2)))});
    }
    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.draco_position_bits);
    encoder.SetEncodingMethod(options.draco_edgebreaker ? draco::MESH_EDGEBREAKER_ENCODING
                                                        : draco::MESH_SEQUENTIAL_ENCODING);
    draco::EncoderBuffer buffer;
    const draco::Status s = encoder.EncodeMeshToBuffer(dm, &buffer);
    if (!s.ok()) return Status(ErrorCode::kInternal, std::string("Draco encoder: ") + s.error_msg());
    return std::vector<std::uint8_t>(buffer.data(), buffer.data() + buffer.size());
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded, "Draco encoder: out of memory");
  }
}

}  // namespace turnstyle::io
