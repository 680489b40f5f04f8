// Raw Draco (.drc) bitstreams: decoding (bounded, isolated) and encoding.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "turnstyle/io/format.h"

namespace turnstyle::io {

/// Triangles and positions as Draco stores them: one vertex per position attribute value
/// (so points that differ only in normals or UVs share a vertex).
struct DracoMesh {
  Mesh mesh;
  std::int64_t points = 0;  ///< Draco's point count (attribute-value combinations)
};

/// Decodes a Draco mesh. `position_attribute_id` selects the position attribute by unique id
/// (glTF's KHR_draco_mesh_compression); −1 takes the first POSITION attribute. A point
/// cloud, a decoder failure, a crash or an overrun of the memory or time bound of
/// `options` is an error value. With `options.draco_worker`, decoded in that kept worker.
Result<DracoMesh> decode_draco(std::span<const std::uint8_t> bytes, const ReadOptions& options = {},
                               int position_attribute_id = -1);

/// decode_draco with the ImportReport of the other readers.
Result<ImportedMesh> read_draco(std::span<const std::uint8_t> bytes, const ReadOptions& options = {});

/// A Draco decoder process kept across decodes: forked once (at the first decode), so a scan
/// does not pay for forking a large process on every decode (issue 38: ~70 ms of a 100k-vertex
/// scan on a host with costly page faults). Each decode keeps the bounds of a forked one —
/// RLIMIT_AS at its address space + draco_memory_bound, the same bound on the growth of its
/// resident set, the deadline — except that it may also reuse the free heap the worker holds
/// from earlier decodes, at most 32 MiB (released beyond). A decode that fails in any way (an
/// error, a crash, a bound, the deadline) ends the process: the next decode starts a fresh one,
/// so no input shares a worker with one that went wrong. The worker
/// closes every file descriptor but its socket and exits when the socket closes. Thread-safe:
/// decodes are serialized. Where fork is unavailable (or unsafe: a sanitized multi-threaded
/// process) it decodes in process, as decode_draco does.
class DracoWorker {
 public:
  DracoWorker();
  ~DracoWorker();  ///< ends the worker
  DracoWorker(const DracoWorker&) = delete;
  DracoWorker& operator=(const DracoWorker&) = delete;

  /// decode_draco's answer for `bytes` under `limits`, from the kept worker.
  Result<DracoMesh> decode(std::span<const std::uint8_t> bytes, const Limits& limits, int position_attribute_id = -1);
  /// Forks the worker now unless one is running (a decode otherwise forks it). A session calls
  /// it before its first scan: a worker forked later shares the session's retained heap
  /// copy-on-write, and the session's next scan then faults on every page of it it writes.
  Status start();
  /// Worker processes started so far (1 while every decode succeeds).
  std::size_t started() const;
  /// Read options (default limits) that decode Draco payloads, raw or in glTF, in this worker.
  ReadOptions read_options() { return ReadOptions{.limits = {}, .draco_isolation = DracoIsolation::kWorkerProcess, .draco_worker = this}; }

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Encodes positions (quantized to options.draco_position_bits) and triangles.
Result<std::vector<std::uint8_t>> encode_draco(const Mesh& mesh, const WriteOptions& options = {});

/// The hard memory bound used for a Draco decode of `input_bytes` bytes:
/// min(limits.max_decode_memory_bytes, 96 MiB + 256 × input_bytes).
std::size_t draco_memory_bound(std::size_t input_bytes, const Limits& limits);

}  // namespace turnstyle::io
