// `turnstyle replay JOURNAL [--model MODEL | --library DB] [--json] [--threads N] [--sort [--multistep]]
// [--replace F[,F…] [--strategy S] [--top N]]`: processes a recorded session (the bridge's
// journal) offline with the Processor, one result per scan, in order, and the decisions of
// each group the journal ended after its scans. A file that is not a journal is refused; exit
// kExitScansFailed when a scan or a decision failed.
#include <cstdio>
#include <iostream>
#include <limits>
#include <optional>

#include "cli.h"
#include "turnstyle/base/parallel.h"
#include "turnstyle/bridge/journal.h"
#include "turnstyle/bridge/scan_result.h"
#include "turnstyle/io/draco.h"

namespace turnstyle::cli {

int cmd_replay(const std::vector<std::string>& argv) {
  std::vector<std::string> with_value = kHeldModelFlags;
  with_value.push_back("--threads");
  with_value.insert(with_value.end(), kGroupDecisionFlags.begin(), kGroupDecisionFlags.end());
  std::vector<std::string> switches = kGroupDecisionSwitches;
  switches.push_back("--json");
  switches.push_back("--spectral");
  auto args = parse_args(argv, with_value, switches);
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1) return usage_error("replay needs one JOURNAL file");
  auto threads = threads_flag(*args);
  if (!threads.ok()) return fail(threads.status());
  auto journal = bridge::read_journal(args->positional[0]);
  if (!journal.ok()) return fail(journal.status());
  for (const std::string& p : journal->problems) std::cerr << "turnstyle: " << args->positional[0] << ": " << p << '\n';
  auto held = model_source(*args, *threads);
  if (!held.ok()) return fail(held.status());
  const std::shared_ptr<const ModelSource> model = *held;
  auto decisions = group_decisions_flags(*args, model ? &model->metric() : nullptr);
  if (!decisions.ok()) return usage_error(decisions.status().message());
  decisions->threads = *threads;
  const Processor processor = model ? Processor(model) : Processor(FeatureOptions{});
  const auto& records = journal->records;
  // The same text a live session sends (bridge/scan_result.h).
  std::vector<std::string> lines(records.size()), errors(records.size());
  std::vector<std::optional<GroupMember>> members(records.size());
  io::DracoWorker draco;  // one decoder process for the recording, as a live session has
  (void)draco.start();     // before the first scan; a failed fork is reported again by the first decode
  Status s = parallel_for(records.size(), *threads, [&](std::size_t i) -> Status {
    bridge::ProcessedScan out = bridge::process_scan(records[i], processor, draco.read_options());
    lines[i] = std::move(out.json);
    errors[i] = std::move(out.error);
    members[i] = std::move(out.member);
    return Status();
  });
  if (!s.ok()) return fail(s);
  // Each group's decisions follow the scan lines before its end in the journal (a live
  // session gives them once the group's scans are processed: the same lines).
  std::vector<std::vector<std::string>> decided;
  if (model && decisions->any()) {
    for (const bridge::SessionGroup& g : bridge::journal_groups(*journal, std::move(members), errors)) {
      decided.push_back(bridge::group_decision_lines(g, *model, *decisions));
    }
  }
  int failed = 0, failed_decisions = 0;
  std::size_t next_group = 0;
  auto print_decisions_before = [&](std::uint64_t offset) {
    for (; next_group < decided.size() && journal->group_ends[next_group].file_offset < offset; ++next_group) {
      for (const std::string& line : decided[next_group]) {
        const nlohmann::json j = nlohmann::json::parse(line);
        failed_decisions += j.contains("error");
        if (args->has("--json")) {
          std::cout << line << '\n';
          continue;
        }
        std::cout << j["type"].get<std::string>() << " of group " << j["group"] << ":";
        if (j.contains("error")) std::cout << " error: " << j["error"].get<std::string>();
        for (const auto& a : j.value("assignments", nlohmann::json::array())) {
          std::cout << " scan " << a["scan_id"] << " " << a["style"].get<std::string>() << "/" << a["function"].get<std::string>() << ";";
        }
        for (const auto& c : j.value("candidates", nlohmann::json::array())) {
          std::cout << " " << c["rank"] << ". " << c["style"].get<std::string>() << " " << c["path"].get<std::string>() << ";";
        }
        std::cout << '\n';
      }
    }
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    print_decisions_before(records[i].file_offset);
    const nlohmann::json j = nlohmann::json::parse(lines[i]);
    failed += j.contains("error");
    if (args->has("--json")) {
      std::cout << lines[i] << '\n';
    } else {
      std::cout << "scan " << j["scan_id"] << ": ";
      if (j.contains("error")) std::cout << "error: " << j["error"].get<std::string>() << '\n';
      else std::cout << j["vertices"] << " vertices" << (j.contains("style") ? ", style " + j["style"].get<std::string>() + ", function " + j["function"].get<std::string>() : "") << '\n';
    }
  }
  print_decisions_before(std::numeric_limits<std::uint64_t>::max());
  if (!args->has("--json") || failed > 0 || failed_decisions > 0) {
    std::cerr << "turnstyle: " << records.size() << " scans replayed, " << failed << " failed";
    if (!decided.empty()) std::cerr << "; " << decided.size() << " groups decided, " << failed_decisions << " decisions failed";
    std::cerr << '\n';
  }
  return failed > 0 || failed_decisions > 0 ? kExitScansFailed : 0;
}

}  // namespace turnstyle::cli
