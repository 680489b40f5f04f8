// How much freed memory a host process keeps for its next scans instead of returning it to the
// system. glibc hands a large block back to the system when it is freed (mmap'd blocks, and a
// heap's free top beyond its trim threshold), so every scan's arrays fault their pages in again:
// on a host where page faults are costly that was a third of a 100k-vertex scan's Processor time
// (docs/benchmarks.md, issue 38). This is process-wide allocator state, so the library never sets
// it; a program that runs scans back to back (serve, replay, the demo) chooses it once in main.
#pragma once

#include <cstddef>

namespace turnstyle::bridge {

struct FreedMemoryPolicy {
  /// Blocks at least this large are still mapped and unmapped on their own (and so always
  /// returned): a 100k-vertex scan's arrays stay below it (its largest is ~7 MB). glibc takes at
  /// most 32 MiB on 64-bit targets, 512 KiB on 32-bit ones.
  std::size_t separate_block_bytes = std::size_t{32} << 20;
  /// Free memory at the top of a heap beyond this goes back to the system. Each allocator arena
  /// (one per concurrently allocating thread, at most) keeps at most its own peak use.
  std::size_t kept_free_bytes = std::size_t{256} << 20;
};

/// Sets the process's allocator to keep freed memory as `policy` says (glibc's M_MMAP_THRESHOLD
/// and M_TRIM_THRESHOLD). Returns false where the allocator has no such setting (not glibc) or
/// refuses the block size (then nothing is changed). Call it before starting threads.
bool keep_freed_memory(const FreedMemoryPolicy& policy = {});

}  // namespace turnstyle::bridge
