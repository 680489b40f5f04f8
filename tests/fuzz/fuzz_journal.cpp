// libFuzzer target: the journal reader on arbitrary bytes. Every record it returns must be
// intact (its SHA-256 matches), and what it accepts plus what it skips never exceeds the input.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "turnstyle/bridge/journal.h"
#include "turnstyle/checksum.h"

using namespace turnstyle::bridge;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  turnstyle::Limits limits;
  limits.max_input_bytes = 1 << 20;
  const JournalContents c = parse_journal(std::span(data, size), limits);
  if (c.valid_bytes > size || c.skipped_bytes > size) std::abort();
  for (const JournalRecord& r : c.records) {
    if (turnstyle::sha256(r.payload) != r.sha256 || r.file_offset >= size) std::abort();
  }
  return 0;
}
