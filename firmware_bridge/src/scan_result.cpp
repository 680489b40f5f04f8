#include "turnstyle/bridge/scan_result.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "turnstyle/decide/model.h"
#include "turnstyle/io/mesh_io.h"

namespace turnstyle::bridge {
namespace {

constexpr std::size_t kEvidenceTop = 3;

/// The top labels of one side: determined ones first, each by descending likelihood.
std::string top_likelihoods(const Eigen::VectorXd& values, const std::vector<bool>& determined, const std::vector<std::string>& names) {
  std::vector<std::size_t> order(static_cast<std::size_t>(values.size()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (determined[a] != determined[b]) return static_cast<bool>(determined[a]);
    return values(static_cast<Eigen::Index>(a)) > values(static_cast<Eigen::Index>(b));
  });
  std::string out = "[";
  for (std::size_t k = 0; k < std::min(kEvidenceTop, order.size()); ++k) {
    const std::size_t i = order[k];
    out += std::string(k ? "," : "") + "{\"label\":" + json_quote(i < names.size() ? names[i] : "") +
           ",\"likelihood\":" + json_number(values(static_cast<Eigen::Index>(i))) + ",\"determined\":" + (determined[i] ? "true" : "false") + "}";
  }
  return out + "]";
}

/// The evidence of a classification: top likelihoods, which distance each side read (the
/// learned function or style metric, or D_f where nothing was learned), the nearest model shape
/// and the metrics whose weighted distances to it are largest (the share of each in D_f).
std::string evidence_json(const Classification& c, const Model& model) {
  const LabelMetric& lm = model.label_metric;
  std::string out = "{\"style\":" + top_likelihoods(c.likelihoods.style, c.likelihoods.style_determined, model.style_names) +
                    ",\"function\":" + top_likelihoods(c.likelihoods.function, c.likelihoods.function_determined, model.function_names) +
                    ",\"reads\":{\"function\":\"" + (lm.function.learned ? "function metric" : "D_f") + "\",\"style\":\"" +
                    (lm.style.learned ? "style metric" : "D_f") + "\"}";
  if (c.nearest >= 0 && static_cast<std::size_t>(c.nearest) < model.size()) {
    const auto t = static_cast<std::size_t>(c.nearest);
    const ShapeLabel& l = model.labels[t];
    const double distance = c.distances(c.nearest);
    out += ",\"nearest\":{\"path\":" + json_quote(model.paths[t]) + ",\"style\":" + json_quote(model.style_names[static_cast<std::size_t>(l.style)]) +
           ",\"function\":" + json_quote(model.function_names[static_cast<std::size_t>(l.function)]) + ",\"distance\":" + json_number(distance) + "}";
    std::vector<std::size_t> order(static_cast<std::size_t>(c.nearest_contributions.size()));
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return c.nearest_contributions(static_cast<Eigen::Index>(a)) > c.nearest_contributions(static_cast<Eigen::Index>(b));
    });
    out += ",\"metrics\":[";
    for (std::size_t k = 0; k < std::min(kEvidenceTop, order.size()); ++k) {
      const std::size_t i = order[k];
      const double share = distance > 0 ? c.nearest_contributions(static_cast<Eigen::Index>(i)) / distance : 0.0;
      out += std::string(k ? "," : "") + "{\"metric\":" + json_quote(i < model.metric_names.size() ? model.metric_names[i] : "") +
             ",\"share\":" + json_number(share) + "}";
    }
    out += "]";
  }
  return out + "}";
}

/// {"outline":"trusted"|"doubtful"|"not computed","descriptors":…,"notes":[…]}.
std::string verdict_json(const FeatureVerdict& v, const ShapeFeatures& f) {
  auto state = [](bool computed, bool trusted) { return !computed ? "\"not computed\"" : trusted ? "\"trusted\"" : "\"doubtful\""; };
  std::string out = std::string("{\"outline\":") + state(f.outline.has_value(), v.outline_trusted) +
                    ",\"descriptors\":" + state(f.descriptors.has_value(), v.descriptors_trusted) + ",\"notes\":[";
  for (std::size_t i = 0; i < v.notes.size(); ++i) out += (i ? "," : "") + json_quote(v.notes[i]);
  return out + "]}";
}

std::string head_json(std::uint64_t scan_id) {
  return "{\"version\":" + std::to_string(kScanResultVersion) + ",\"type\":\"scan\",\"scan_id\":" + std::to_string(scan_id);
}

}  // namespace

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : "null";
}

std::string json_quote(std::string_view text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

std::string error_result_json(std::uint64_t scan_id, std::string_view message) {
  return head_json(scan_id) + ",\"error\":" + json_quote(message) + "}";
}

ProcessedScan process_scan(const JournalRecord& scan, const Processor& processor, const io::ReadOptions& read) {
  std::string head = head_json(scan.scan_id);
  if (scan.group != 0) head += ",\"group\":" + std::to_string(scan.group);
  head += ",\"bytes\":" + std::to_string(scan.payload.size());
  auto mesh = io::decode_mesh(scan.payload, io::MeshFormat::kUnknown, read);
  auto result = mesh.ok() ? processor.process(mesh->mesh) : Result<ProcessResult>(mesh.status());
  if (!result.ok()) {
    ProcessedScan failed(head + ",\"error\":" + json_quote(result.status().to_string()) + "}");
    failed.error = result.status().to_string();
    return failed;
  }
  const StageTimings& t = result->timings;
  std::string out = head + ",\"vertices\":" + std::to_string(result->vertices) + ",\"faces\":" + std::to_string(result->faces) +
                    ",\"symmetry_score\":" + json_number(result->features.symmetry_score) + ",\"timings_ms\":{\"prepare\":" +
                    json_number(t.prepare) + ",\"spectral\":" + json_number(t.spectral) + ",\"outline\":" + json_number(t.outline) +
                    ",\"describe\":" + json_number(t.describe) + ",\"verdict\":" + json_number(t.verdict) +
                    ",\"decide\":" + json_number(t.decide) + "}" +
                    ",\"verdict\":" + verdict_json(result->verdict, result->features);
  const Model* model = result->model.get();
  ProcessedScan processed;
  if (model && result->classification) {
    const Classification& c = *result->classification;
    auto name = [](const std::vector<std::string>& names, int i) {
      return i >= 0 && static_cast<std::size_t>(i) < names.size() ? names[static_cast<std::size_t>(i)] : std::string();
    };
    out += ",\"style\":" + json_quote(name(model->style_names, c.style)) + ",\"function\":" +
           json_quote(name(model->function_names, c.function)) + ",\"style_by\":\"" + label_source(c.likelihoods.style_by_neighbour) +
           "\",\"function_by\":\"" + label_source(c.likelihoods.function_by_neighbour) + "\",\"evidence\":" + evidence_json(c, *model);
    processed.member = GroupMember{std::move(result->features), c, std::move(result->verdict), result->model};
  }
  processed.json = out + "}";
  return processed;
}

std::string scan_result_json(const JournalRecord& scan, const Processor& processor, const io::ReadOptions& read) {
  return process_scan(scan, processor, read).json;
}

}  // namespace turnstyle::bridge
