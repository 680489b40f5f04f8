// `turnstyle replay JOURNAL [--model MODEL] [--json] [--threads N]`: processes a recorded
// session (the bridge's journal) offline with the Processor, one result per scan, in order.
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/parallel.h"

namespace turnstyle::cli {

int cmd_replay(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"--model", "--threads"}, {"--json"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1) return usage_error("replay needs one JOURNAL file");
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  auto journal = bridge::read_journal(args->positional[0]);
  if (!journal.ok()) return fail(journal.status());
  for (const std::string& p : journal->problems) std::cerr << "turnstyle: " << args->positional[0] << ": " << p << '\n';
  std::shared_ptr<const Model> model;
  if (auto m = args->value("--model")) {
    auto loaded = load_model(*m);
    if (!loaded.ok()) return fail(loaded.status());
    model = std::make_shared<const Model>(std::move(*loaded));
  }
  const Processor processor = model ? Processor(model) : Processor(FeatureOptions{});
  const auto& records = journal->records;
  std::vector<nlohmann::json> lines(records.size());
  Status s = parallel_for(records.size(), *threads, [&](std::size_t i) -> Status {
    const bridge::JournalRecord& r = records[i];
    nlohmann::json j = {{"version", 1}, {"scan_id", r.scan_id}, {"bytes", r.payload.size()}};
    auto mesh = io::decode_mesh(r.payload);
    auto result = mesh.ok() ? processor.process(mesh->mesh) : Result<ProcessResult>(mesh.status());
    if (!result.ok()) {
      j["error"] = result.status().to_string();
    } else {
      j["vertices"] = result->vertices;
      j["faces"] = result->faces;
      j["symmetry_score"] = result->features.symmetry_score;
      j["timings_ms"] = {{"prepare", result->timings.prepare}, {"spectral", result->timings.spectral}, {"outline", result->timings.outline},
                         {"describe", result->timings.describe}, {"decide", result->timings.decide}};
      if (result->classification && model) {
        const Classification& c = *result->classification;
        j["style"] = c.style >= 0 ? model->style_names[static_cast<std::size_t>(c.style)] : "";
        j["function"] = c.function >= 0 ? model->function_names[static_cast<std::size_t>(c.function)] : "";
      }
    }
    lines[i] = std::move(j);
    return Status();
  });
  if (!s.ok()) return fail(s);
  int failed = 0;
  for (const nlohmann::json& j : lines) {
    failed += j.contains("error");
    if (args->has("--json")) {
      std::cout << j.dump() << '\n';
    } else {
      std::cout << "scan " << j["scan_id"] << ": ";
      if (j.contains("error")) std::cout << "error: " << j["error"].get<std::string>() << '\n';
      else std::cout << j["vertices"] << " vertices" << (j.contains("style") ? ", style " + j["style"].get<std::string>() + ", function " + j["function"].get<std::string>() : "") << '\n';
    }
  }
  if (!args->has("--json")) std::cerr << records.size() << " scans replayed, " << failed << " failed\n";
  return 0;
}

}  // namespace turnstyle::cli
