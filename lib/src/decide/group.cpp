#include "turnstyle/decide/group.h"

#include <algorithm>
#include <cmath>

#include "turnstyle/base/parallel.h"

namespace turnstyle {
namespace {

Status check_members(const Model& model, std::span<const GroupMember> members) {
  if (members.empty()) return Status(ErrorCode::kInvalidArgument, "group decision: the group has no processed scan");
  if (model.size() == 0) return Status(ErrorCode::kInvalidArgument, "group decision: the model has no labelled shapes");
  for (std::size_t i = 0; i < members.size(); ++i) {
    const Classification& c = members[i].classification;
    if (static_cast<std::size_t>(c.distances.size()) != model.size() ||
        static_cast<std::size_t>(c.likelihoods.style.size()) != model.style_names.size() ||
        static_cast<std::size_t>(c.likelihoods.function.size()) != model.function_names.size()) {
      return Status(ErrorCode::kInvalidArgument, "group decision: member " + std::to_string(i) + " was not classified against this model");
    }
  }
  return Status();
}

/// Which distance a group matrix holds: D_f, or one side of the label metric.
enum class GroupSide { kCombined, kFunction, kStyle };

/// A distance over the model's shapes followed by the members (multi-step sorting needs every
/// pair): D_f, or the model's learned function or style metric. For D_f the finite entries of
/// `known` (members × members) are taken as they are.
Result<Eigen::MatrixXd> group_matrix(const Model& model, std::span<const GroupMember> members, const Eigen::MatrixXd& known, GroupSide side,
                                     unsigned threads) {
  const auto n = static_cast<Eigen::Index>(model.size()), q = static_cast<Eigen::Index>(members.size());
  const Eigen::MatrixXd& training =
      side == GroupSide::kFunction ? model.function_combined : side == GroupSide::kStyle ? model.style_combined : model.combined;
  const Eigen::VectorXd& weight =
      side == GroupSide::kFunction ? model.label_metric.function.weight : side == GroupSide::kStyle ? model.label_metric.style.weight : model.weights.weight;
  auto row_of = [&](const Classification& c) -> const Eigen::VectorXd& {
    return side == GroupSide::kFunction ? c.function_distances : side == GroupSide::kStyle ? c.style_distances : c.distances;
  };
  Eigen::MatrixXd d(n + q, n + q);
  d.topLeftCorner(n, n) = training;
  d.bottomRightCorner(q, q).setZero();
  for (Eigen::Index a = 0; a < q; ++a) {
    const Eigen::VectorXd& row = row_of(members[static_cast<std::size_t>(a)].classification);
    if (row.size() != n) return Status(ErrorCode::kInvalidArgument, "group decision: member " + std::to_string(a) + " lacks the model's label distances");
    d.block(n + a, 0, 1, n) = row.transpose();
    d.block(0, n + a, n, 1) = row;
  }
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  const bool have = side == GroupSide::kCombined && known.rows() == q && known.cols() == q;
  for (Eigen::Index a = 0; a < q; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) {
      if (have && std::isfinite(known(a, b))) {
        d(n + a, n + b) = d(n + b, n + a) = known(a, b);
      } else {
        pairs.emplace_back(a, b);
      }
    }
  }
  TS_RETURN_IF_ERROR(parallel_for(pairs.size(), threads, [&](std::size_t p) -> Status {
    const Eigen::Index a = pairs[p].first, b = pairs[p].second;
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd per_metric,
                        metric_distances(model, members[static_cast<std::size_t>(a)].features, members[static_cast<std::size_t>(b)].features));
    d(n + a, n + b) = d(n + b, n + a) = per_metric.dot(weight);
    return Status();
  }));
  return d;
}

}  // namespace

Result<double> member_distance(const Model& model, const GroupMember& a, const GroupMember& b) {
  TS_ASSIGN_OR_RETURN(Eigen::VectorXd per_metric, metric_distances(model, a.features, b.features));
  return per_metric.dot(model.weights.weight);
}

Result<GroupSort> sort_group(const Model& model, std::span<const GroupMember> members, const GroupSortOptions& options) {
  TS_RETURN_IF_ERROR(check_members(model, members));
  GroupSort out;
  out.style_names = model.style_names;
  int group_style = kUnknownLabel;
  if (!options.style.empty()) {
    const auto it = std::find(out.style_names.begin(), out.style_names.end(), options.style);
    group_style = static_cast<int>(it - out.style_names.begin());
    if (it == out.style_names.end()) out.style_names.push_back(options.style);
  }
  const int styles = static_cast<int>(out.style_names.size()), functions = static_cast<int>(model.function_names.size());
  SortOptions sort = options.sort;
  sort.threads = options.threads;
  for (int f : options.unavailable_functions) {
    if (f < 0 || f >= functions) return Status(ErrorCode::kInvalidArgument, "group decision: unavailable function out of range");
    for (int s = 0; s < styles; ++s) {
      if (group_style < 0 || s == group_style) sort.unavailable.push_back({s, f});
    }
  }
  const std::vector<ShapeLabel> known(members.size(), ShapeLabel{group_style, kUnknownLabel});
  const std::size_t q = members.size();
  out.style_by_neighbour.assign(q, false);
  out.function_by_neighbour.assign(q, false);
  if (!sort.multistep) {
    // Free labels of the group: not carried by a model shape, not unavailable, of its style.
    std::vector<ShapeLabel> pool;
    for (int s = 0; s < styles; ++s) {
      if (group_style >= 0 && s != group_style) continue;
      for (int f = 0; f < functions; ++f) {
        const ShapeLabel l{s, f};
        if (std::find(model.labels.begin(), model.labels.end(), l) == model.labels.end() &&
            std::find(sort.unavailable.begin(), sort.unavailable.end(), l) == sort.unavailable.end()) {
          pool.push_back(l);
        }
      }
    }
    std::vector<Likelihoods> lik;
    for (const GroupMember& m : members) lik.push_back(m.classification.likelihoods);
    TS_ASSIGN_OR_RETURN(LabelAssignment a, assign_labels(lik, known, pool, sort));
    out.labels = std::move(a.labels);
    out.cost = std::move(a.cost);
    for (std::size_t i = 0; i < q; ++i) {
      out.style_by_neighbour[i] = group_style < 0 && lik[i].style_by_neighbour;
      out.function_by_neighbour[i] = lik[i].function_by_neighbour;
    }
    return out;
  }
  TS_ASSIGN_OR_RETURN(const Eigen::MatrixXd d, group_matrix(model, members, options.member_distances, GroupSide::kCombined, options.threads));
  Eigen::MatrixXd function_d, style_d;
  if (model.label_metric.function.learned) {
    TS_ASSIGN_OR_RETURN(function_d, group_matrix(model, members, {}, GroupSide::kFunction, options.threads));
  }
  if (model.label_metric.style.learned) {
    TS_ASSIGN_OR_RETURN(style_d, group_matrix(model, members, {}, GroupSide::kStyle, options.threads));
  }
  std::vector<ShapeLabel> labels = model.labels;
  labels.insert(labels.end(), known.begin(), known.end());
  TS_ASSIGN_OR_RETURN(SortResult sorted, sort_shapes(function_d.size() > 0 ? function_d : d, style_d.size() > 0 ? style_d : d, labels,
                                                     styles, functions, sort));
  const std::size_t n = model.size();
  out.labels.assign(sorted.labels.begin() + static_cast<std::ptrdiff_t>(n), sorted.labels.end());
  out.cost.assign(sorted.cost.begin() + static_cast<std::ptrdiff_t>(n), sorted.cost.end());
  for (std::size_t i = 0; i < q; ++i) {
    out.style_by_neighbour[i] = sorted.style_by_neighbour[n + i];
    out.function_by_neighbour[i] = sorted.function_by_neighbour[n + i];
  }
  out.steps = sorted.steps;
  return out;
}

Result<std::vector<GroupReplacement>> replace_for_group(const Model& model, std::span<const GroupMember> members,
                                                        std::span<const int> member_functions, std::span<const int> missing_functions,
                                                        ReplacementStrategy strategy) {
  TS_RETURN_IF_ERROR(check_members(model, members));
  if (member_functions.size() != members.size()) return Status(ErrorCode::kInvalidArgument, "group replacement: one function per member needed");
  const int functions = static_cast<int>(model.function_names.size());
  Eigen::MatrixXd to_library(static_cast<Eigen::Index>(members.size()), static_cast<Eigen::Index>(model.size()));
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (member_functions[i] < 0 || member_functions[i] >= functions) {
      return Status(ErrorCode::kInvalidArgument, "group replacement: member " + std::to_string(i) + " has no function");
    }
    to_library.row(static_cast<Eigen::Index>(i)) = members[i].classification.distances.transpose();
  }
  std::vector<GroupReplacement> out;
  for (int missing : missing_functions) {
    if (missing < 0 || missing >= functions) return Status(ErrorCode::kInvalidArgument, "group replacement: missing function out of range");
    const std::string& name = model.function_names[static_cast<std::size_t>(missing)];
    if (std::find(member_functions.begin(), member_functions.end(), missing) != member_functions.end()) {
      return Status(ErrorCode::kInvalidArgument, "group replacement: '" + name + "' is missing but a scan of the group has that function");
    }
    TS_ASSIGN_OR_RETURN(std::vector<ReplacementCandidate> ranked, rank_replacements(to_library, member_functions, model.labels,
                                                                                    model.function_consistency, missing, strategy));
    if (ranked.empty()) {
      return Status(ErrorCode::kNotFound, "group replacement: no style of the model has a '" + name +
                                              "' together with one of the group's functions, so no candidate can be ranked");
    }
    out.push_back({missing, std::move(ranked)});
  }
  return out;
}

}  // namespace turnstyle
