// Group decisions (issue 19's targets). Part 1: a live session of 45 synthetic chess scans
// (9 sets × 5 pieces, Draco GLB) through the simulator, the loopback link and SessionLoop with
// the real Processor and a model trained by the thesis's protocol (set 1 and every pawn: 13
// shapes, outline metric as in §7.5.1); the other 32 pieces are one group of unknown styles. Measured: from the group's last
// scan result to its group_sort line (the decision's cost beyond the last result), against the
// mean processing time of one scan in the same run; multi-step on the same group afterwards.
// Part 2: a patient of 9 crowns against a library of 10 000 shapes (1000 styles × 10 tooth
// types): the group_replace decision for two missing types. The library's features are not
// computed: each crown's D_f row to the library is synthesized (what its processing would have
// computed, 10 000 pair distances) and its likelihoods computed from it, as the processor does;
// the time of that per-scan step is printed beside the decision's.
// Usage: bench_groups [JOURNAL_DIR]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "turnstyle/base/random.h"
#include "turnstyle/bridge/group_decision.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/synth/synthetic.h"

#include "bench_usage.h"

using namespace turnstyle;
using namespace turnstyle::bridge;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t) { return 1000 * std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<std::uint8_t> piece_scan(int set, int piece) {
  const synth::ChessStyle style = synth::random_chess_style(4000 + static_cast<std::uint64_t>(set));
  auto glb = io::encode_glb(synth::scanned_chess_piece(static_cast<synth::ChessPiece>(piece), style, 31 * static_cast<std::uint64_t>(set) + static_cast<std::uint64_t>(piece)),
                            {.draco = true});
  return glb.ok() ? *glb : std::vector<std::uint8_t>{};
}

int chess_session(const std::filesystem::path& dir) {
  const FeatureOptions features;
  const Processor plain(features);
  std::vector<TrainingShape> training;
  std::vector<std::pair<std::uint64_t, std::vector<std::uint8_t>>> queries;
  std::vector<std::string> truth(64);
  for (int s = 1; s <= 9; ++s) {
    for (int f = 0; f < synth::kChessPieces; ++f) {
      std::vector<std::uint8_t> scan = piece_scan(s, f);
      if (scan.empty()) return 1;
      const std::string style = "set" + std::to_string(s), function = synth::chess_piece_name(static_cast<synth::ChessPiece>(f));
      if (s == 1 || f == 0) {
        auto mesh = io::decode_mesh(scan);
        auto shape = mesh.ok() ? plain.features(mesh->mesh) : Result<ShapeFeatures>(mesh.status());
        if (!shape.ok()) return std::fprintf(stderr, "%s\n", shape.status().to_string().c_str()), 1;
        training.push_back({style + "_" + function, style, function, std::move(*shape)});
      } else {
        truth[queries.size() + 1] = style + "/" + function;
        queries.emplace_back(queries.size() + 1, std::move(scan));
      }
    }
  }
  auto model = train_model(std::move(training), features, {.metrics = MetricSet::kOutline});  // the thesis's chess metric
  if (!model.ok()) return std::fprintf(stderr, "%s\n", model.status().to_string().c_str()), 1;
  const auto shared = std::make_shared<const Model>(std::move(*model));
  const Processor processor(shared);
  const auto journal_path = dir / "bench_groups.journal";
  std::filesystem::remove(journal_path);
  auto journal = Journal::open(journal_path);
  if (!journal.ok()) return 1;
  LoopbackLink link;
  ScanSender scanner({.chunk_bytes = kMaxChunkBytes});
  for (auto& [id, bytes] : queries) scanner.enqueue(id, PayloadFormat::kGlb, bytes, 1);
  scanner.end_group(1);
  const GroupDecisions single{.sort = true};
  std::optional<SessionGroup> kept;
  Clock::time_point last_result;
  double decision_ms = -1, processing_ms = 0;
  std::mutex timing;  // processing_ms, summed by the two workers
  std::string line;
  SessionLoopOptions lo;
  lo.workers = 2;
  double multistep_ms = -1;
  lo.member_distance = [&](const GroupMember& a, const GroupMember& b) { return member_distance(*shared, a, b); };
  lo.decide = [&](const SessionGroup& g) {
    kept = g;
    std::vector<std::string> lines = group_decision_lines(g, *shared, single);
    const auto t = Clock::now();  // multi-step on the pairs the workers computed as results came in
    const auto multi = group_decision_lines(g, *shared, {.sort = true, .multistep = true, .threads = 2});
    multistep_ms = ms_since(t);
    lines.insert(lines.end(), multi.begin(), multi.end());
    return lines;
  };
  lo.on_decision = [&](std::uint64_t, const std::string& json) {
    if (decision_ms >= 0) return;  // the single-step line comes first
    decision_ms = ms_since(last_result) - multistep_ms;
    line = json;
  };
  SessionLoop loop(*journal, link.host(),
                   [&](const JournalRecord& r) {
                     const auto t = Clock::now();
                     ProcessedScan out = process_scan(r, processor);
                     const double ms = ms_since(t);
                     std::lock_guard<std::mutex> lock(timing);
                     processing_ms += ms;
                     return out;
                   },
                   [&](std::uint64_t, const std::string&) { last_result = Clock::now(); }, lo);
  const auto start = Clock::now();
  while (decision_ms < 0) {
    scanner.poll(link.device());
    if (!loop.poll().ok()) return 1;
    link.step();
    if (ms_since(start) > 20 * 60 * 1000.0) return std::fprintf(stderr, "timed out\n"), 1;
    std::this_thread::sleep_for(std::chrono::microseconds(lo.idle_sleep_us));  // as SessionLoop::run
  }
  int right = 0, function_right = 0;
  for (std::size_t id = 1; id <= queries.size(); ++id) {
    const std::string key = "{\"scan_id\":" + std::to_string(id) + ",";
    const std::size_t at = line.find(key);
    const std::size_t s = line.find("\"style\":\"", at), f = line.find("\"function\":\"", at);
    if (at == std::string::npos || s == std::string::npos || f == std::string::npos) continue;
    const std::string style = line.substr(s + 9, line.find('"', s + 9) - s - 9), function = line.substr(f + 12, line.find('"', f + 12) - f - 12);
    right += truth[id] == style + "/" + function;
    function_right += truth[id].substr(truth[id].find('/') + 1) == function;
  }
  int known = 0;
  for (Eigen::Index a = 0; a < kept->member_distances.rows(); ++a) {
    for (Eigen::Index b = 0; b < a; ++b) known += std::isfinite(kept->member_distances(a, b));
  }
  double warm_multistep_ms = std::numeric_limits<double>::infinity();  // the same decision again, best of 5
  for (int r = 0; r < 5; ++r) {
    const auto w = Clock::now();
    (void)group_decision_lines(*kept, *shared, {.sort = true, .multistep = true, .threads = 2});
    warm_multistep_ms = std::min(warm_multistep_ms, ms_since(w));
  }
  kept->member_distances.resize(0, 0);  // multi-step again, every pair computed at the decision
  auto t = Clock::now();
  (void)group_decision_lines(*kept, *shared, {.sort = true, .multistep = true, .threads = 2});
  const double cold_multistep_ms = ms_since(t);
  // Of which the distances between the group's scans (one thread):
  t = Clock::now();
  for (std::size_t a = 0; a < kept->members.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) (void)metric_distances(*shared, kept->members[a].features, kept->members[b].features);
  }
  const double pairs_ms = ms_since(t);
  std::printf("chess group of %zu scans against a %zu-shape model: group_sort %.2f ms after the last scan result (single-step); "
              "one scan's processing %.0f ms (mean) — ratio %.5f; multi-step %.1f ms (again: %.1f ms, best of 5) with %d of %zu pair "
              "distances computed by the workers as results came in, %.1f ms computing them all at the decision (all %zu alone: %.1f ms on one thread); "
              "labels right %d of %zu (functions %d)\n",
              queries.size(), shared->size(), decision_ms, processing_ms / static_cast<double>(queries.size()),
              decision_ms / (processing_ms / static_cast<double>(queries.size())), multistep_ms, warm_multistep_ms, known,
              kept->members.size() * (kept->members.size() - 1) / 2, cold_multistep_ms, kept->members.size() * (kept->members.size() - 1) / 2,
              pairs_ms, right, queries.size(), function_right);
  std::filesystem::remove(journal_path);
  return 0;
}

int patient_against_library() {
  constexpr int kStyles = 1000, kFunctions = 10, kCrowns = 9;
  Model model;
  for (int s = 0; s < kStyles; ++s) model.style_names.push_back("patient" + std::to_string(s));
  for (int f = 0; f < kFunctions; ++f) model.function_names.push_back("t" + std::to_string(f));
  Rng rng(17);
  // Each library shape: a style offset and a function offset in a plane, D_f their distance.
  std::vector<double> style_at(kStyles), function_at(kFunctions);
  for (double& v : style_at) v = rng.uniform(0, 1);
  for (int f = 0; f < kFunctions; ++f) function_at[static_cast<std::size_t>(f)] = 3.0 * f;
  for (int s = 0; s < kStyles; ++s) {
    for (int f = 0; f < kFunctions; ++f) {
      model.labels.push_back({s, f});
      model.paths.push_back("library/" + model.style_names[static_cast<std::size_t>(s)] + "_t" + std::to_string(f) + ".glb");
    }
  }
  model.function_consistency = Eigen::MatrixXd::Constant(kFunctions, kFunctions, 1.0);
  for (int f = 0; f < kFunctions; ++f) model.function_consistency(f, f) = 0;
  const double patient_style = 0.5;
  std::vector<GroupMember> members(kCrowns);
  std::vector<std::uint64_t> ids;
  const auto t0 = Clock::now();
  for (int c = 0; c < kCrowns; ++c) {  // the crowns present: t0…t8; t9 is missing
    Eigen::VectorXd d(static_cast<Eigen::Index>(model.size()));
    for (std::size_t i = 0; i < model.size(); ++i) {
      const ShapeLabel& l = model.labels[i];
      d(static_cast<Eigen::Index>(i)) = std::abs(style_at[static_cast<std::size_t>(l.style)] - patient_style) +
                                        std::abs(function_at[static_cast<std::size_t>(l.function)] - function_at[static_cast<std::size_t>(c)]) +
                                        rng.uniform(0, 0.05);
    }
    auto lik = label_likelihoods(d, model.labels, kStyles, kFunctions);
    if (!lik.ok()) return std::fprintf(stderr, "%s\n", lik.status().to_string().c_str()), 1;
    members[static_cast<std::size_t>(c)].classification.distances = std::move(d);
    members[static_cast<std::size_t>(c)].classification.likelihoods = std::move(*lik);
    ids.push_back(static_cast<std::uint64_t>(c + 1));
  }
  const double per_scan_ms = ms_since(t0) / kCrowns;
  SessionGroup g;
  g.end.group = 5;
  g.end.name = "new patient";
  g.end.declared_scans = kCrowns;
  g.scan_ids = ids;
  g.members = std::move(members);
  const GroupDecisions replace{.replace = {"t9"}, .strategy = ReplacementStrategy::kWeighted, .top = 10};
  double best = 1e300;
  std::string line;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t = Clock::now();
    auto lines = group_decision_lines(g, model, replace);
    best = std::min(best, ms_since(t));
    line = lines.at(0);
  }
  const bool ok = line.find("\"candidates\":[{\"rank\":1") != std::string::npos;
  std::printf("patient of %d crowns against a %zu-shape library: group_replace (sort + weighted ranking, top 10) %.2f ms (best of 5); "
              "per crown, likelihoods from its D_f row %.2f ms (processing, not the decision); %s\n",
              kCrowns, model.size(), best, per_scan_ms, ok ? "candidates ranked" : line.c_str());
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage = "usage: bench_groups [DIR (the temporary folder)]";
  bench::answer_help(argc, argv, usage);
  const std::filesystem::path dir = argc > 1 ? bench::positional(argc, argv, 1, "", usage) : std::filesystem::temp_directory_path().c_str();
  if (int rc = patient_against_library(); rc != 0) return rc;
  return chess_session(dir);
}
