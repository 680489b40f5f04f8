#include "turnstyle/bridge/group_decision.h"

#include <algorithm>

#include "turnstyle/bridge/scan_result.h"

namespace turnstyle::bridge {
namespace {

std::string head(const char* type, const SessionGroup& g) {
  const std::size_t received = g.members.size() + g.failed.size();
  const std::size_t unreceived = g.end.declared_scans > received ? g.end.declared_scans - received : 0;
  return "{\"version\":" + std::to_string(kGroupDecisionVersion) + ",\"type\":\"" + type + "\",\"group\":" + std::to_string(g.end.group) +
         ",\"name\":" + json_quote(g.end.name) + ",\"declared_scans\":" + std::to_string(g.end.declared_scans) +
         ",\"scans\":" + std::to_string(g.members.size()) + ",\"unreceived\":" + std::to_string(unreceived);
}

std::string failed_json(const SessionGroup& g) {
  std::string out = ",\"failed\":[";
  for (std::size_t i = 0; i < g.failed.size(); ++i) {
    out += std::string(i ? "," : "") + "{\"scan_id\":" + std::to_string(g.failed[i].first) + ",\"error\":" + json_quote(g.failed[i].second) + "}";
  }
  return out + "]";
}

std::string source_json(std::uint64_t id, const std::map<std::uint64_t, std::string>* sources) {
  if (!sources) return {};
  const auto it = sources->find(id);
  return it == sources->end() ? std::string() : ",\"source\":" + json_quote(it->second);
}

Result<int> function_of(const Model& model, const std::string& name) {
  TS_ASSIGN_OR_RETURN(int f, model.function_id(name));
  if (f < 0) return Status(ErrorCode::kInvalidArgument, "an empty missing function");
  return f;
}

}  // namespace

Result<std::vector<std::string>> parse_function_list(std::string_view list) {
  std::vector<std::string> out;
  for (std::size_t at = 0; at <= list.size();) {
    const std::size_t comma = std::min(list.find(',', at), list.size());
    if (comma == at) return Status(ErrorCode::kInvalidArgument, "missing functions: an empty name in '" + std::string(list) + "'");
    out.emplace_back(list.substr(at, comma - at));
    at = comma + 1;
  }
  return out;
}

Status check_group_decisions(const GroupDecisions& d, const Model* model) {
  if (!d.any()) return Status();
  if (!model) return Status(ErrorCode::kInvalidArgument, "group decisions need a model (--model): the labels come from its shapes");
  if (d.top < 1) return Status(ErrorCode::kInvalidArgument, "group decisions: top must be at least 1");
  for (const std::string& name : d.replace) {
    if (!function_of(*model, name).ok()) {
      std::string known;
      for (const std::string& f : model->function_names) known += (known.empty() ? "" : ", ") + f;
      return Status(ErrorCode::kInvalidArgument, "missing function '" + name + "' is not one of the model's functions (" + known + ")");
    }
  }
  return Status();
}

std::vector<std::string> group_decision_lines(const SessionGroup& g, const Model& model, const GroupDecisions& d,
                                              const std::map<std::uint64_t, std::string>* sources) {
  std::vector<std::string> lines;
  if (d.sort) {
    GroupSortOptions o;
    o.style = g.end.name;
    o.sort.multistep = d.multistep;
    o.threads = d.threads;
    o.member_distances = g.member_distances;
    std::string line = head("group_sort", g) + ",\"multistep\":" + (d.multistep ? "true" : "false");
    auto sorted = sort_group(model, g.members, o);
    if (!sorted.ok()) {
      line += ",\"error\":" + json_quote(sorted.status().to_string());
    } else {
      line += ",\"steps\":" + std::to_string(sorted->steps) + ",\"assignments\":[";
      for (std::size_t i = 0; i < g.members.size(); ++i) {
        const ShapeLabel& l = sorted->labels[i];
        const char* style_by = !g.end.name.empty() ? "given" : label_source(sorted->style_by_neighbour[i]);
        line += std::string(i ? "," : "") + "{\"scan_id\":" + std::to_string(g.scan_ids[i]) + source_json(g.scan_ids[i], sources) +
                ",\"style\":" + json_quote(sorted->style_names[static_cast<std::size_t>(l.style)]) +
                ",\"function\":" + json_quote(model.function_names[static_cast<std::size_t>(l.function)]) + ",\"cost\":" + json_number(sorted->cost[i]) +
                ",\"style_by\":\"" + style_by + "\",\"function_by\":\"" + label_source(sorted->function_by_neighbour[i]) +
                "\",\"trusted\":" + (g.members[i].verdict.trusted() ? "true" : "false") + "}";
      }
      line += "]";
    }
    lines.push_back(line + failed_json(g) + "}");
  }
  if (d.replace.empty()) return lines;
  // The patient's scans get their functions under the uniqueness constraint, as one style (the
  // group's name, or a new one) that has none of the missing functions.
  GroupSortOptions o;
  o.style = g.end.name.empty() ? "group " + std::to_string(g.end.group) : g.end.name;
  std::vector<int> missing;
  Status bad;
  for (const std::string& name : d.replace) {
    auto f = function_of(model, name);
    if (!f.ok()) bad = f.status();
    else missing.push_back(*f);
  }
  o.unavailable_functions = missing;
  Result<GroupSort> sorted = bad.ok() ? sort_group(model, g.members, o) : Result<GroupSort>(bad);
  std::vector<int> functions;
  std::string functions_json = ",\"functions\":[";
  if (sorted.ok()) {
    for (std::size_t i = 0; i < g.members.size(); ++i) {
      functions.push_back(sorted->labels[i].function);
      functions_json += std::string(i ? "," : "") + "{\"scan_id\":" + std::to_string(g.scan_ids[i]) + source_json(g.scan_ids[i], sources) +
                        ",\"function\":" + json_quote(model.function_names[static_cast<std::size_t>(sorted->labels[i].function)]) +
                        ",\"trusted\":" + (g.members[i].verdict.trusted() ? "true" : "false") + "}";
    }
  }
  functions_json += "]";
  for (std::size_t k = 0; k < d.replace.size(); ++k) {
    std::string line = head("group_replace", g) + ",\"missing\":" + json_quote(d.replace[k]) + ",\"strategy\":\"" + strategy_name(d.strategy) + "\"";
    Result<std::vector<GroupReplacement>> ranked =
        sorted.ok() ? replace_for_group(model, g.members, functions, std::span<const int>(&missing[k], 1), d.strategy)
                    : Result<std::vector<GroupReplacement>>(sorted.status());
    if (!ranked.ok()) {
      line += ",\"error\":" + json_quote(ranked.status().to_string());
    } else {
      line += functions_json + ",\"candidates\":[";
      const std::vector<ReplacementCandidate>& c = ranked->front().candidates;
      for (std::size_t r = 0; r < std::min(d.top, c.size()); ++r) {
        const auto shape = static_cast<std::size_t>(c[r].library_index);
        line += std::string(r ? "," : "") + "{\"rank\":" + std::to_string(r + 1) + ",\"style\":" +
                json_quote(model.style_names[static_cast<std::size_t>(c[r].style)]) + ",\"function\":" + json_quote(d.replace[k]) +
                ",\"path\":" + json_quote(model.paths[shape]) + ",\"distance\":" + json_number(c[r].score) + "}";
      }
      line += "]";
    }
    lines.push_back(line + failed_json(g) + "}");
  }
  return lines;
}

std::vector<std::string> group_decision_lines(const SessionGroup& g, const ModelSource& source, const GroupDecisions& d,
                                              const std::map<std::uint64_t, std::string>* sources) {
  if (!d.any()) return {};
  std::vector<ShapeFeatures> features;
  for (const GroupMember& m : g.members) features.push_back(m.features);
  Result<std::shared_ptr<const Model>> model = source.model_for(features, d.multistep ? ModelUse::kPairwise : ModelUse::kGroup);
  Status failed = model.status();
  SessionGroup against;
  if (model.ok()) {
    against = g;
    for (GroupMember& m : against.members) {
      if (m.model == *model) continue;
      auto c = classify(**model, m.features);
      if (!c.ok()) {
        failed = c.status();
        break;
      }
      m.classification = std::move(*c);
      m.model = *model;
    }
  }
  if (failed.ok()) return group_decision_lines(against, **model, d, sources);
  std::vector<std::string> lines;
  const std::string error = ",\"error\":" + json_quote(failed.to_string()) + failed_json(g) + "}";
  if (d.sort) lines.push_back(head("group_sort", g) + ",\"multistep\":" + (d.multistep ? "true" : "false") + error);
  for (const std::string& missing : d.replace) {
    lines.push_back(head("group_replace", g) + ",\"missing\":" + json_quote(missing) + ",\"strategy\":\"" + strategy_name(d.strategy) + "\"" + error);
  }
  return lines;
}

SessionGroup journal_group(const JournalContents& contents, const JournalGroupEnd& end, std::vector<std::optional<GroupMember>>& processed,
                           const std::vector<std::string>& errors) {
  SessionGroup g;
  g.end = end;
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < contents.records.size(); ++i) {
    if (contents.records[i].group == end.group && contents.records[i].file_offset < end.file_offset) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return contents.records[a].scan_id < contents.records[b].scan_id; });
  for (std::size_t i : order) {
    const std::uint64_t id = contents.records[i].scan_id;
    if (i < processed.size() && processed[i]) {
      g.scan_ids.push_back(id);
      g.members.push_back(std::move(*processed[i]));
      processed[i].reset();
    } else {
      g.failed.emplace_back(id, i < errors.size() && !errors[i].empty() ? errors[i] : "not classified (no model)");
    }
  }
  return g;
}

std::vector<SessionGroup> journal_groups(const JournalContents& contents, std::vector<std::optional<GroupMember>> processed,
                                         const std::vector<std::string>& errors) {
  std::vector<SessionGroup> groups;
  for (const JournalGroupEnd& end : contents.group_ends) groups.push_back(journal_group(contents, end, processed, errors));
  return groups;
}

}  // namespace turnstyle::bridge
