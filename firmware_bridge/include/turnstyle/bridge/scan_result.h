// One scan's result as the JSON line every consumer sees (docs/results.md, "scan result"):
// the same text whether the scan arrived live (serve, the C API, RESULT frames) or is replayed
// from a recording, so "replay gives the same results as live" holds by construction.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

#include "turnstyle/bridge/journal.h"
#include "turnstyle/processor.h"

namespace turnstyle::bridge {

/// Decodes the scan's payload, runs the processor and renders
/// {"version":1,"scan_id":…,"bytes":…,"vertices":…,"faces":…,"symmetry_score":…,
///  "timings_ms":{…},"style":…,"function":…,"style_by":…,"function_by":…} (labels and how
///  each was reached — "likelihood" or "nearest_neighbour" — only with a model), or
/// {"version":1,"scan_id":…,"bytes":…,"error":"…"}. One line, no trailing newline.
std::string scan_result_json(const JournalRecord& scan, const Processor& processor);

/// {"version":1,"scan_id":…,"error":"…"}.
std::string error_result_json(std::uint64_t scan_id, std::string_view message);

/// `text` as a JSON string literal, quotes included.
std::string json_quote(std::string_view text);

}  // namespace turnstyle::bridge
