// One scan's result as the JSON line every consumer sees (docs/json.md, "scan result"):
// the same text whether the scan arrived live (serve, the C API, RESULT frames) or is replayed
// from a recording, so "replay gives the same results as live" holds by construction.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "turnstyle/bridge/journal.h"
#include "turnstyle/decide/group.h"
#include "turnstyle/io/format.h"
#include "turnstyle/pipeline/processor.h"

namespace turnstyle::bridge {

/// The scan result schema's version (docs/json.md).
inline constexpr int kScanResultVersion = 2;

/// What processing one stored scan gave: its JSON line and, when a model classified it, what a
/// group decision needs of it (group.h). Converts from a bare JSON line (a processor without
/// group decisions, e.g. recording only).
struct ProcessedScan {
  ProcessedScan() = default;
  ProcessedScan(std::string line) : json(std::move(line)) {}  // NOLINT: implicit on purpose
  std::string json;
  std::string error;                  ///< why the scan gave no result ("" when it did)
  std::optional<GroupMember> member;
};

/// Decodes the scan's payload, runs the processor and renders
/// {"version":2,"type":"scan","scan_id":…,"group":…,"bytes":…,"vertices":…,"faces":…,
///  "symmetry_score":…,"timings_ms":{…},"style":…,"function":…,"style_by":…,"function_by":…,
///  "evidence":{…}} (labels, how each was reached and the evidence — the top likelihoods, the
/// nearest model shape, the metrics that made its distance — only with a model; "group" only
/// for a scan of a group), or {"version":2,"type":"scan","scan_id":…,"bytes":…,"error":"…"}.
/// One line, no trailing newline. `read`: how the payload is decoded (a session passes its kept
/// Draco worker, io::DracoWorker).
ProcessedScan process_scan(const JournalRecord& scan, const Processor& processor, const io::ReadOptions& read = {});
/// process_scan's JSON line.
std::string scan_result_json(const JournalRecord& scan, const Processor& processor, const io::ReadOptions& read = {});

/// {"version":2,"type":"scan","scan_id":…,"error":"…"}.
std::string error_result_json(std::uint64_t scan_id, std::string_view message);

/// `text` as a JSON string literal, quotes included.
std::string json_quote(std::string_view text);
/// The shortest text that reads back as the same double; null for NaN or infinity.
std::string json_number(double v);

}  // namespace turnstyle::bridge
