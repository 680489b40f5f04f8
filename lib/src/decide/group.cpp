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

/// D_f over the model's shapes followed by the members (multi-step sorting needs every pair),
/// and the model's learned function and style metrics over the same shapes (empty for a side
/// not learned). Each members' pair's metrics are computed once; for D_f alone the finite
/// entries of `known` (members × members) are taken as they are.
struct GroupMatrices {
  Eigen::MatrixXd combined, function, style;
};

Result<GroupMatrices> group_matrices(const Model& model, std::span<const GroupMember> members, const Eigen::MatrixXd& known, unsigned threads) {
  const auto n = static_cast<Eigen::Index>(model.size()), q = static_cast<Eigen::Index>(members.size());
  const LabelMetric& label = model.label_metric;
  if (model.combined.rows() != n || model.combined.cols() != n) {
    return Status(ErrorCode::kInvalidArgument, "multi-step sorting needs D_f between the model's shapes, and this model holds none (a query model)");
  }
  auto block = [&](const Eigen::MatrixXd& training, const Eigen::VectorXd Classification::*row) -> Result<Eigen::MatrixXd> {
    Eigen::MatrixXd d(n + q, n + q);
    d.topLeftCorner(n, n) = training;
    d.bottomRightCorner(q, q).setZero();
    for (Eigen::Index a = 0; a < q; ++a) {
      const Eigen::VectorXd& r = members[static_cast<std::size_t>(a)].classification.*row;
      if (r.size() != n) return Status(ErrorCode::kInvalidArgument, "group decision: member " + std::to_string(a) + " lacks the model's label distances");
      d.block(n + a, 0, 1, n) = r.transpose();
      d.block(0, n + a, n, 1) = r;
    }
    return d;
  };
  GroupMatrices out;
  TS_ASSIGN_OR_RETURN(out.combined, block(model.combined, &Classification::distances));
  if (label.function.learned) {
    TS_ASSIGN_OR_RETURN(out.function, block(model.function_combined, &Classification::function_distances));
  }
  if (label.style.learned) {
    TS_ASSIGN_OR_RETURN(out.style, block(model.style_combined, &Classification::style_distances));
  }
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  const bool have = !label.learned() && known.rows() == q && known.cols() == q;
  for (Eigen::Index a = 0; a < q; ++a) {
    for (Eigen::Index b = 0; b < a; ++b) {
      if (have && std::isfinite(known(a, b))) {
        out.combined(n + a, n + b) = out.combined(n + b, n + a) = known(a, b);
      } else {
        pairs.emplace_back(a, b);
      }
    }
  }
  TS_RETURN_IF_ERROR(parallel_for(pairs.size(), threads, [&](std::size_t p) -> Status {
    const Eigen::Index a = n + pairs[p].first, b = n + pairs[p].second;
    TS_ASSIGN_OR_RETURN(const Eigen::VectorXd per_metric, metric_distances(model, members[static_cast<std::size_t>(pairs[p].first)].features,
                                                                           members[static_cast<std::size_t>(pairs[p].second)].features));
    out.combined(a, b) = out.combined(b, a) = per_metric.dot(model.weights.weight);
    if (label.function.learned) out.function(a, b) = out.function(b, a) = per_metric.dot(label.function.weight);
    if (label.style.learned) out.style(a, b) = out.style(b, a) = per_metric.dot(label.style.weight);
    return Status();
  }));
  return out;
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
  TS_ASSIGN_OR_RETURN(const GroupMatrices d, group_matrices(model, members, options.member_distances, options.threads));
  std::vector<ShapeLabel> labels = model.labels;
  labels.insert(labels.end(), known.begin(), known.end());
  TS_ASSIGN_OR_RETURN(SortResult sorted, sort_shapes(d.function.size() > 0 ? d.function : d.combined, d.style.size() > 0 ? d.style : d.combined,
                                                     labels, styles, functions, sort));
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
