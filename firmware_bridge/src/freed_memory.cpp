#include "turnstyle/bridge/freed_memory.h"

#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace turnstyle::bridge {

bool keep_freed_memory(const FreedMemoryPolicy& policy) {
#if defined(__GLIBC__)
  if (policy.separate_block_bytes > INT_MAX || policy.kept_free_bytes > INT_MAX) return false;
  // Setting either disables glibc's adaptive threshold (which stops at 32 MiB and lets the heap
  // trim at twice the last freed block).
  if (::mallopt(M_MMAP_THRESHOLD, static_cast<int>(policy.separate_block_bytes)) != 1) return false;
  return ::mallopt(M_TRIM_THRESHOLD, static_cast<int>(policy.kept_free_bytes)) == 1;
#else
  (void)policy;
  return false;
#endif
}

}  // namespace turnstyle::bridge
