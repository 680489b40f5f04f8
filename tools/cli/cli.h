// Internal to the turnstyle CLI: argument handling shared by the subcommands.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "turnstyle/base/status.h"
#include "turnstyle/bridge/group_decision.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/io/draco.h"
#include "turnstyle/io/format.h"
#include "turnstyle/io/manifest.h"
#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/decide/model_source.h"
#include "turnstyle/store/library_model.h"

namespace turnstyle::cli {

/// Positional arguments and --flags (a flag takes the next word as its value when listed in
/// `with_value`).
struct Args {
  std::vector<std::string> positional;
  std::vector<std::pair<std::string, std::string>> flags;

  bool has(const std::string& flag) const;
  std::optional<std::string> value(const std::string& flag) const;
};

Result<Args> parse_args(const std::vector<std::string>& argv, const std::vector<std::string>& with_value,
                        const std::vector<std::string>& switches);

/// A mesh from a path, or a built-in synthetic one named "synth:NAME" (see synthetic_names()).
Result<io::ImportedMesh> load_mesh(const std::string& spec, const io::ReadOptions& options = {});
std::vector<std::string> synthetic_names();

/// Writes JSON to stdout (compact unless pretty).
void print_json(const nlohmann::json& j);

int cmd_info(const std::vector<std::string>& args);
int cmd_synth(const std::vector<std::string>& args);
int cmd_demo(const std::vector<std::string>& args);
int cmd_analyze(const std::vector<std::string>& args);
int cmd_outline(const std::vector<std::string>& args);

/// A progress bar on stderr ("features [#####     ] 12/45  eta 8 s"), redrawn at most every
/// 100 ms; silent when quiet or when stderr is not a terminal (then one line at the end).
class Progress {
 public:
  Progress(std::string label, std::size_t total, bool quiet);
  void tick();  ///< thread-safe
  void done();
 private:
  void draw(bool final);
  std::string label_;
  std::size_t total_, count_ = 0;
  bool quiet_, tty_;
  double start_, last_draw_ = -1;
};

/// Features of every manifest entry: files read and decoded, then the Processor's stages, on
/// `threads` shapes at a time. The first failing entry's error names its path and line. With
/// `verdicts`, each entry's verdict (verdict.h) too. Draco payloads are decoded in `draco`, or
/// in a decoder process kept for this batch.
Result<std::vector<ShapeFeatures>> manifest_features(const std::vector<io::ManifestEntry>& entries, const FeatureOptions& options,
                                                     unsigned threads, bool quiet, std::vector<FeatureVerdict>* verdicts = nullptr,
                                                     io::DracoWorker* draco = nullptr);
/// Features of scans given as payload bytes (what arrived over the link), as above.
Result<std::vector<ShapeFeatures>> payload_features(const std::vector<std::string>& names, const std::vector<std::vector<std::uint8_t>>& payloads,
                                                    const FeatureOptions& options, unsigned threads, bool quiet, io::DracoWorker* draco = nullptr);
/// Reads and validates a model file.
Result<Model> load_model(const std::string& path);
/// Upper bound of --samples (points per outline curve) for analyze and outline.
constexpr long kMaxOutlineSamples = 65536;
/// The integer value of `flag`, checked to lie in [lo, hi]; `absent` when the flag is not given.
Result<long> count_flag(const Args& args, const std::string& flag, long lo, long hi, long absent);
/// Flags of serve and replay that ask for group decisions, and the switches.
inline const std::vector<std::string> kGroupDecisionFlags = {"--replace", "--strategy", "--top"};
inline const std::vector<std::string> kGroupDecisionSwitches = {"--sort", "--multistep"};
/// The group decisions those flags ask for (--sort [--multistep], --replace F[,F…]
/// [--strategy S] [--top N]), checked against the model (null: none loaded).
Result<bridge::GroupDecisions> group_decisions_flags(const Args& args, const Model* model);
/// The descriptor set of --descriptors (default all) and the feature options it and --spectral
/// ask for: what train, library add and the --library queries compute or look up; and the
/// outline metrics of --outline height|height+width (default height+width) that train and
/// library learn combine.
struct MetricChoice {
  MetricSet set = MetricSet::kAll;
  FeatureOptions options;
  OutlineMetrics outline = OutlineMetrics::kHeightAndWidth;
};
Result<MetricChoice> metric_flags(const Args& args);
/// A library opened read-only with the model `library learn` kept for --descriptors and
/// --spectral (what classify and replace --library query).
struct LearnedLibrary {
  std::unique_ptr<io::SqliteLibrary> store;
  LibraryModel model;
};
Result<LearnedLibrary> open_learned_library(const std::string& path, const Args& args);
/// The flags of the commands that hold a model — sort, serve, replay: --model MODEL, or
/// --library DB [--descriptors D] [--spectral] [--max-pairs N]: with the library's signature
/// index, each scan, group or batch against the library's styles nearest to it
/// (library_neighbourhood.h; D_f between its shapes within N pairs, default 100 000); without
/// one, the library held whole (library_as_model, at most N pairs). nullptr when neither is given.
inline const std::vector<std::string> kHeldModelFlags = {"--model", "--library", "--descriptors", "--max-pairs"};
Result<std::shared_ptr<const ModelSource>> model_source(const Args& args, unsigned threads);
/// What a query runs against: the model file of --model, or the learned library of --library
/// (exactly one is set).
struct QueryTarget {
  std::optional<Model> model;
  std::optional<LearnedLibrary> library;
  /// The model's, or the library's learned metric (feature options, label names, weights).
  const Model& metric() const { return model ? *model : library->model.metric; }
};
Result<QueryTarget> load_query_target(const Args& args);
/// Worker count from --threads (0 / absent = hardware concurrency).
Result<unsigned> threads_flag(const Args& args);
/// The flags of a streamed library query (classify / replace --library): --exact (every shape,
/// not the signature index), --candidates N, --probes N, with `threads` workers.
inline const std::vector<std::string> kLibrarySearchFlags = {"--candidates", "--probes"};
Result<LibraryQueryOptions> library_query_flags(const Args& args, unsigned threads);

/// Writes `sets` synthetic chess sets × 5 pieces as Draco GLB scans with a manifest.csv into
/// `dir` (`multipart`: every pawn's ball a separate part, ChessStyle::separate_head); returns
/// the manifest's entries.
Result<std::vector<io::ManifestEntry>> write_chess_dataset(const std::filesystem::path& dir, std::uint64_t seed, int sets,
                                                           bool multipart = false);

/// Writes the synthetic teeth (6 mouths A–F × 2 sides, the second side as a–f mirrored, × 10
/// tooth types; mouth F is mouth D meshed differently) as Draco GLB with a manifest.csv.
Result<std::vector<io::ManifestEntry>> write_teeth_dataset(const std::filesystem::path& dir, std::uint64_t seed, bool mirror_copies = false);

int cmd_train(const std::vector<std::string>& args);
int cmd_replay(const std::vector<std::string>& args);
int cmd_serve(const std::vector<std::string>& args);
int cmd_record(const std::vector<std::string>& args);
int cmd_classify(const std::vector<std::string>& args);
int cmd_sort(const std::vector<std::string>& args);
int cmd_replace(const std::vector<std::string>& args);
int cmd_library(const std::vector<std::string>& args);

/// The exit code of serve, record and replay when the session ran but not every scan came
/// through (a scan failed to decode, process or transfer, or processing did not finish).
inline constexpr int kExitScansFailed = 3;

/// Prints "turnstyle: <message>" to stderr and returns the exit code for it.
int fail(const Status& status);
int usage_error(const std::string& message);

}  // namespace turnstyle::cli
