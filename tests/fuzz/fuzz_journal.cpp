// libFuzzer target: the two recording readers on arbitrary bytes. The journal: every record
// it returns must be intact (its SHA-256 matches), what it accepts plus what it skips never
// exceeds the input, and bytes it refuses are refused with a message. The wire recording: its
// packets fit the input and the size bound. The bytes also go in behind a valid journal header
// and a valid wire-recording header, so the fuzzer reaches the records and the packets.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include <vector>

#include "turnstyle/base/checksum.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/wire_recording.h"

using namespace turnstyle::bridge;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  turnstyle::Limits limits;
  limits.max_input_bytes = 1 << 20;
  std::vector<std::uint8_t> journal = encode_journal_header(new_file_header(kJournalFormat, "fuzz"));
  journal.insert(journal.end(), data, data + size);
  for (const auto bytes : {std::span<const std::uint8_t>(data, size), std::span<const std::uint8_t>(journal)}) {
    const auto c = parse_journal(bytes, limits);
    if (!c.ok()) {
      if (c.status().message().empty()) std::abort();
      continue;
    }
    if (c->valid_bytes > bytes.size() || c->skipped_bytes > bytes.size()) std::abort();
    for (const JournalRecord& r : c->records) {
      if (turnstyle::sha256(r.payload) != r.sha256 || r.file_offset >= bytes.size()) std::abort();
    }
    for (const JournalGroupEnd& g : c->group_ends) {
      if (g.file_offset >= bytes.size() || g.name.size() > kMaxGroupNameBytes || c->header.format < 3) std::abort();
    }
  }
  std::vector<std::uint8_t> wire = {'T', 'S', 'W', 'R', 1, 0, 0, 0};
  wire.insert(wire.end(), data, data + size);
  for (const auto bytes : {std::span<const std::uint8_t>(data, size), std::span<const std::uint8_t>(wire)}) {
    auto w = parse_wire_recording(bytes);
    if (!w.ok()) continue;
    std::size_t total = 0;
    for (const WirePacket& p : w->packets) {
      if (p.bytes.size() > kMaxRecordedPacketBytes) std::abort();
      total += p.bytes.size() + 17;
    }
    if (total > bytes.size() || w->damaged_tail == w->problem.empty()) std::abort();
  }
  return 0;
}
