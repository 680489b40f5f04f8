// Decisions over a group of scans — a chess set on the turntable, one patient's mouth — from
// what processing each scan already computed: its features and its classification against the
// model (D_f to every model shape and the §7.2.1 likelihoods). Sorting under the uniqueness
// constraint (§7.2.2, multi-step §7.2.2.1) and the replacement candidates for a patient's
// missing functions (§7.3.2, §7.5.3). Nothing per scan is recomputed; only multi-step sorting
// adds the distances between the group's own scans.
#pragma once
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "turnstyle/decide/model.h"
#include "turnstyle/decide/style.h"

namespace turnstyle {

/// One scan of a group: its features, its classification against the model, and whether its
/// features can be trusted (reported with the decision; the decision uses them all).
struct GroupMember {
  ShapeFeatures features;
  Classification classification;
  FeatureVerdict verdict;
  /// The model `classification` was computed against, when known: a decision against another
  /// model (a library's shapes near the whole group) classifies the member again.
  std::shared_ptr<const Model> model = {};
};

struct GroupSortOptions {
  /// The group's style (its set, its patient): every member has it, and each gets a distinct
  /// function. A style the model does not know joins the label space (a new set). Empty: the
  /// members' styles are unknown as well and they take free (style, function) labels of the
  /// model's label space (the thesis's batch of §7.2.2).
  std::string style;
  std::vector<int> unavailable_functions = {};///< functions no member can have (a patient's missing teeth)
  SortOptions sort = {};                   ///< multistep, weights (`unavailable` is filled from the above)
  unsigned threads = 1;                    ///< multi-step: the distances between the members and the loop (sets sort.threads)
  /// Multi-step: D_f between the members already known (members × members, NaN where not;
  /// empty: none) — a session computes them as the scans come in; the rest are computed here.
  /// A model with a learned label metric needs each pair's metrics, so it computes them all.
  Eigen::MatrixXd member_distances = {};
};

struct GroupSort {
  std::vector<std::string> style_names;  ///< the model's, then the group's style when it is new
  std::vector<ShapeLabel> labels;        ///< per member, complete
  std::vector<double> cost;              ///< per member: −(l_f + l_s) of its label
  std::vector<bool> style_by_neighbour, function_by_neighbour;  ///< per member (see label_likelihoods)
  int steps = 1;
};

/// D_f between two members (what multi-step sorting needs of each pair).
Result<double> member_distance(const Model& model, const GroupMember& a, const GroupMember& b);

/// Labels every member under the uniqueness constraint, the model's shapes as the training
/// set. Single-step assigns from the members' own likelihoods; multi-step (§7.2.2.1) runs
/// sort_shapes over the model and the members on the model's function and style metrics (D_f
/// for a side not learned). Error when the members cannot all get
/// distinct free labels (say, more members than free functions), naming the counts.
Result<GroupSort> sort_group(const Model& model, std::span<const GroupMember> members, const GroupSortOptions& options);

/// Ranked donors of one missing function for a patient group.
struct GroupReplacement {
  int missing_function = kUnknownLabel;
  std::vector<ReplacementCandidate> candidates;  ///< ascending by score (rank_replacements)
};

/// For each missing function, the model's styles ranked as donors (rank_replacements) from the
/// members' D_f rows and `member_functions` (one per member, e.g. from sort_group with the
/// patient's style and the missing functions unavailable). Error for a missing function that
/// is also a member's, or one no model style can supply together with a member's function.
Result<std::vector<GroupReplacement>> replace_for_group(const Model& model, std::span<const GroupMember> members,
                                                        std::span<const int> member_functions, std::span<const int> missing_functions,
                                                        ReplacementStrategy strategy);

}  // namespace turnstyle
