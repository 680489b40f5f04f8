// `turnstyle replay JOURNAL [--model MODEL] [--json] [--threads N]`: processes a recorded
// session (the bridge's journal) offline with the Processor, one result per scan, in order. A
// file that is not a journal is refused; exit kExitScansFailed when a scan failed.
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/scan_result.h"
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
  // The same text a live session sends (bridge/scan_result.h).
  std::vector<std::string> lines(records.size());
  Status s = parallel_for(records.size(), *threads, [&](std::size_t i) -> Status {
    lines[i] = bridge::scan_result_json(records[i], processor);
    return Status();
  });
  if (!s.ok()) return fail(s);
  int failed = 0;
  for (const std::string& line : lines) {
    const nlohmann::json j = nlohmann::json::parse(line);
    failed += j.contains("error");
    if (args->has("--json")) {
      std::cout << line << '\n';
    } else {
      std::cout << "scan " << j["scan_id"] << ": ";
      if (j.contains("error")) std::cout << "error: " << j["error"].get<std::string>() << '\n';
      else std::cout << j["vertices"] << " vertices" << (j.contains("style") ? ", style " + j["style"].get<std::string>() + ", function " + j["function"].get<std::string>() : "") << '\n';
    }
  }
  if (!args->has("--json") || failed > 0) std::cerr << "turnstyle: " << records.size() << " scans replayed, " << failed << " failed\n";
  return failed > 0 ? kExitScansFailed : 0;
}

}  // namespace turnstyle::cli
