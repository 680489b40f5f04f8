#include "turnstyle/bridge/scan_result.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "turnstyle/io/mesh_io.h"
#include "turnstyle/model.h"

namespace turnstyle::bridge {
namespace {

/// Shortest text that reads back as the same double; null for NaN or infinity (JSON has none).
std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : "null";
}

}  // namespace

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
  return "{\"version\":1,\"scan_id\":" + std::to_string(scan_id) + ",\"error\":" + json_quote(message) + "}";
}

std::string scan_result_json(const JournalRecord& scan, const Processor& processor) {
  std::string head = "{\"version\":1,\"scan_id\":" + std::to_string(scan.scan_id) + ",\"bytes\":" + std::to_string(scan.payload.size());
  auto mesh = io::decode_mesh(scan.payload);
  auto result = mesh.ok() ? processor.process(mesh->mesh) : Result<ProcessResult>(mesh.status());
  if (!result.ok()) return head + ",\"error\":" + json_quote(result.status().to_string()) + "}";
  const StageTimings& t = result->timings;
  std::string out = head + ",\"vertices\":" + std::to_string(result->vertices) + ",\"faces\":" + std::to_string(result->faces) +
                    ",\"symmetry_score\":" + number(result->features.symmetry_score) + ",\"timings_ms\":{\"prepare\":" +
                    number(t.prepare) + ",\"spectral\":" + number(t.spectral) + ",\"outline\":" + number(t.outline) +
                    ",\"describe\":" + number(t.describe) + ",\"decide\":" + number(t.decide) + "}";
  const Model* model = processor.model().get();
  if (model && result->classification) {
    const Classification& c = *result->classification;
    auto name = [](const std::vector<std::string>& names, int i) {
      return i >= 0 && static_cast<std::size_t>(i) < names.size() ? names[static_cast<std::size_t>(i)] : std::string();
    };
    out += ",\"style\":" + json_quote(name(model->style_names, c.style)) + ",\"function\":" +
           json_quote(name(model->function_names, c.function)) + ",\"style_by\":\"" + label_source(c.likelihoods.style_by_neighbour) +
           "\",\"function_by\":\"" + label_source(c.likelihoods.function_by_neighbour) + "\"";
  }
  return out + "}";
}

}  // namespace turnstyle::bridge
