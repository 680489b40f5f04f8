// A session's group decisions as the JSON lines every consumer sees (docs/json.md,
// "group_sort" / "group_replace"): what the host asked for (GroupDecisions), the group as the
// session has it when it ends (SessionGroup: its stored end, its processed scans), and the lines
// computed from them with group.h. The same text live (serve, the C API) and replayed, since
// both hand the same journaled group to the same function.
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "turnstyle/bridge/journal.h"
#include "turnstyle/decide/group.h"
#include "turnstyle/decide/model_source.h"

namespace turnstyle::bridge {

/// The group decisions schema's version (docs/json.md).
inline constexpr int kGroupDecisionVersion = 1;

/// Which decisions the host wants when a group ends.
struct GroupDecisions {
  bool sort = false;                 ///< a group_sort line
  bool multistep = false;            ///< §7.2.2.1 for it
  std::vector<std::string> replace = {};  ///< missing functions: a group_replace line each
  ReplacementStrategy strategy = ReplacementStrategy::kWeighted;
  std::size_t top = 5;               ///< candidates per missing function
  unsigned threads = 1;              ///< multi-step distances between the group's scans
  bool any() const { return sort || !replace.empty(); }
};

/// "6M,1I" → {"6M", "1I"}: the missing functions of --replace and group_replace; error for an
/// empty name ("", "6M,,1I").
Result<std::vector<std::string>> parse_function_list(std::string_view list);

/// Checks the request against the model before a session starts: a model is needed, and every
/// missing function must be one of its functions (the error lists them).
Status check_group_decisions(const GroupDecisions& decisions, const Model* model);

/// A group when it ends: the stored end and the scans of it the session processed, in scan
/// order — classified members, and the scans that failed with their error line's message.
struct SessionGroup {
  JournalGroupEnd end;
  std::vector<std::uint64_t> scan_ids;  ///< of `members`, ascending
  std::vector<GroupMember> members;
  std::vector<std::pair<std::uint64_t, std::string>> failed;
  Eigen::MatrixXd member_distances;  ///< D_f between members known already (NaN: not; empty: none)
};

/// The decision lines of one group (sort first, then one replacement line per missing
/// function); a decision that cannot be made is a line with "error". `sources` names scans
/// where the host knows their source (a simulated scanner's files).
std::vector<std::string> group_decision_lines(const SessionGroup& group, const Model& model, const GroupDecisions& decisions,
                                              const std::map<std::uint64_t, std::string>* sources = nullptr);
/// The same against the model `source` gives for the group's members (model_source.h): a
/// library's shapes near them, with D_f between those shapes for multi-step sorting. A member
/// classified against another model is classified against that one first. When the source
/// gives no model, every line carries its error.
std::vector<std::string> group_decision_lines(const SessionGroup& group, const ModelSource& source, const GroupDecisions& decisions,
                                              const std::map<std::uint64_t, std::string>* sources = nullptr);

/// One group of a journal: the scans stored in it before its end, classified ones moved out
/// of `processed` (`processed[i]` and `errors[i]` of `contents.records[i]`), the others
/// failed with their error. What replay decides on; a live session's group holds the same.
SessionGroup journal_group(const JournalContents& contents, const JournalGroupEnd& end, std::vector<std::optional<GroupMember>>& processed,
                           const std::vector<std::string>& errors);
/// journal_group of every group end, in the order they are stored.
std::vector<SessionGroup> journal_groups(const JournalContents& contents, std::vector<std::optional<GroupMember>> processed,
                                         const std::vector<std::string>& errors);

}  // namespace turnstyle::bridge
