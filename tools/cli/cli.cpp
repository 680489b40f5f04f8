#include "cli.h"
#include "turnstyle/io/mesh_features.h"

#include "turnstyle/io/model_file.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>
#include <sstream>
#include <mutex>
#include <unistd.h>

#include "turnstyle/base/parallel.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/store/library_neighbourhood.h"
#include "turnstyle/synth/synthetic.h"

namespace turnstyle::cli {

bool Args::has(const std::string& flag) const {
  return std::any_of(flags.begin(), flags.end(), [&](const auto& f) { return f.first == flag; });
}

std::optional<std::string> Args::value(const std::string& flag) const {
  for (const auto& f : flags) {
    if (f.first == flag) return f.second;
  }
  return std::nullopt;
}

Result<Args> parse_args(const std::vector<std::string>& argv, const std::vector<std::string>& with_value,
                        const std::vector<std::string>& switches) {
  Args a;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& s = argv[i];
    if (s.size() > 1 && s[0] == '-' && s != "-") {
      if (std::find(with_value.begin(), with_value.end(), s) != with_value.end()) {
        if (i + 1 >= argv.size()) return Status(ErrorCode::kInvalidArgument, s + " needs a value");
        a.flags.emplace_back(s, argv[++i]);
      } else if (std::find(switches.begin(), switches.end(), s) != switches.end()) {
        a.flags.emplace_back(s, "");
      } else {
        return Status(ErrorCode::kInvalidArgument, "unknown option " + s);
      }
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

std::vector<std::string> synthetic_names() {
  return {"icosphere", "torus", "genus2", "genus3", "tentacles", "capsule", "pawn", "bent_tube", "rectangle", "broken"};
}

Result<io::ImportedMesh> load_mesh(const std::string& spec, const io::ReadOptions& options) {
  if (spec.rfind("synth:", 0) != 0) return io::read_mesh(spec, options);
  const std::string name = spec.substr(6);
  io::ImportedMesh m;
  if (name == "icosphere") m.mesh = synth::icosphere(4);
  else if (name == "torus") m.mesh = synth::uv_torus(1.0, 0.35, 64, 24);
  else if (name == "genus2") m.mesh = synth::genus_surface(2, 0.05);
  else if (name == "genus3") m.mesh = synth::genus_surface(3, 0.05);
  else if (name == "tentacles") m.mesh = synth::tentacles({0.6, 1.0, 1.4, 1.8, 2.2}, 5, 7).mesh;
  else if (name == "capsule") m.mesh = synth::capsule(0.5, 2.0, 48, 24);
  else if (name == "rectangle") m.mesh = synth::rectangle(2.0, 1.0, 40, 20);
  else if (name == "bent_tube") m.mesh = synth::bent_tube(0.2, 1.0, 2.0, 48, 24);
  else if (name == "pawn") {
    // Base, stem, collar with an overhanging underside, ball.
    std::vector<synth::ProfilePoint> p = {{0.0, 0.0}, {1.0, 0.0}, {1.0, 0.15}, {0.75, 0.25}, {0.45, 0.35}, {0.35, 0.6},
                                          {0.33, 1.0}, {0.7, 0.88}, {0.74, 0.95}, {0.6, 1.05}, {0.3, 1.1}};
    for (int i = 0; i <= 16; ++i) {
      const double a = (-60.0 + 150.0 * i / 16) * 3.14159265358979 / 180;
      p.push_back({0.26 * std::cos(a), 1.33 + 0.26 * std::sin(a)});
    }
    p.back().radius = 0.0;
    m.mesh = synth::revolution_surface(p, 96, 300);
  }
  else if (name == "broken") {
    // A mesh with one of every problem: for trying `turnstyle info` on something bad.
    m.mesh = synth::icosphere(1);
    const Eigen::Index n = m.mesh.num_vertices(), f = m.mesh.num_faces();
    m.mesh.positions.conservativeResize(n + 2, 3);
    m.mesh.positions.row(n) = m.mesh.positions.row(0);  // a split vertex (weld restores it)
    m.mesh.positions.row(n + 1) << 5, 5, 5;              // isolated
    m.mesh.triangles.conservativeResize(f + 3, 3);
    m.mesh.triangles.row(f) = m.mesh.triangles.row(0);   // duplicate
    m.mesh.triangles.row(f + 1) << 1, 1, 2;              // degenerate
    std::swap(m.mesh.triangles(3, 1), m.mesh.triangles(3, 2));  // flipped
    m.mesh.triangles(f + 2, 0) = static_cast<std::int32_t>(n);  // uses the split copy
    m.mesh.triangles(f + 2, 1) = 3;
    m.mesh.triangles(f + 2, 2) = 7;
  } else {
    std::string known;
    for (const auto& s : synthetic_names()) known += " " + s;
    return Status(ErrorCode::kNotFound, "no built-in mesh '" + name + "' (known:" + known + ")");
  }
  m.report.source_points = m.mesh.num_vertices();
  return m;
}

void print_json(const nlohmann::json& j) { std::cout << j.dump(2) << '\n'; }

namespace {
double now_seconds() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
std::mutex progress_mutex;  // serializes stderr redraws of every Progress
}  // namespace

Progress::Progress(std::string label, std::size_t total, bool quiet)
    : label_(std::move(label)), total_(total), quiet_(quiet), tty_(isatty(2) != 0), start_(now_seconds()) {}

void Progress::tick() {
  std::lock_guard<std::mutex> lock(progress_mutex);
  ++count_;
  draw(false);
}

void Progress::done() {
  std::lock_guard<std::mutex> lock(progress_mutex);
  draw(true);
}

void Progress::draw(bool final) {
  if (quiet_) return;
  const double t = now_seconds() - start_;
  if (!final && (!tty_ || t - last_draw_ < 0.1)) return;
  last_draw_ = t;
  constexpr int kWidth = 24;
  const int filled = total_ ? static_cast<int>(kWidth * count_ / total_) : kWidth;
  std::string bar = "[" + std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(kWidth - filled), ' ') + "]";
  std::string eta;
  if (!final && count_ > 0 && count_ < total_) eta = "  eta " + std::to_string(static_cast<int>(std::ceil(t / count_ * (total_ - count_)))) + " s";
  if (final) {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "  %.1f s", t);
    eta = seconds;
  }
  std::cerr << (tty_ ? "\r" : "") << label_ << ' ' << bar << ' ' << count_ << '/' << total_ << eta << (final ? "\n" : "   ") << std::flush;
}

namespace {

/// Features of `count` shapes whose mesh `load(i, reading)` returns, in parallel, with a
/// progress bar. `reading` decodes Draco payloads in `draco`, or in a decoder process of this
/// batch's own, started before its first shape.
Result<std::vector<ShapeFeatures>> features_of(std::size_t count,
                                               const std::function<Result<io::ImportedMesh>(std::size_t, const io::ReadOptions&)>& load,
                                               const std::function<std::string(std::size_t)>& name, const FeatureOptions& options,
                                               unsigned threads, bool quiet, std::vector<FeatureVerdict>* verdicts, io::DracoWorker* draco) {
  io::DracoWorker own;
  if (draco == nullptr) (void)own.start();  // a failed fork is reported again by the first decode
  const io::ReadOptions reading = (draco ? *draco : own).read_options();
  Progress progress("features", count, quiet);
  auto out = io::features_of_meshes(count, [&](std::size_t i) { return load(i, reading); }, name, options, threads, [&] { progress.tick(); }, verdicts);
  progress.done();
  return out;
}

}  // namespace

Result<std::vector<ShapeFeatures>> manifest_features(const std::vector<io::ManifestEntry>& entries, const FeatureOptions& options,
                                                     unsigned threads, bool quiet, std::vector<FeatureVerdict>* verdicts, io::DracoWorker* draco) {
  return features_of(
      entries.size(), [&](std::size_t i, const io::ReadOptions& reading) { return io::read_mesh(entries[i].file, reading); },
      [&](std::size_t i) { return entries[i].path + " (manifest line " + std::to_string(entries[i].line) + ")"; }, options, threads, quiet,
      verdicts, draco);
}

Result<std::vector<ShapeFeatures>> payload_features(const std::vector<std::string>& names, const std::vector<std::vector<std::uint8_t>>& payloads,
                                                    const FeatureOptions& options, unsigned threads, bool quiet, io::DracoWorker* draco) {
  return features_of(
      payloads.size(),
      [&](std::size_t i, const io::ReadOptions& reading) { return io::decode_mesh(payloads[i], io::MeshFormat::kUnknown, reading); },
      [&](std::size_t i) { return names[i]; }, options, threads, quiet, nullptr, draco);
}

Result<Model> load_model(const std::string& path) { return io::read_model_file(path); }

Result<MetricChoice> metric_flags(const Args& args) {
  MetricChoice c;
  TS_ASSIGN_OR_RETURN(c.set, parse_metric_set(args.value("--descriptors").value_or("all")));
  c.options = metric_feature_options(c.set, args.has("--spectral"));
  TS_ASSIGN_OR_RETURN(c.outline, parse_outline_metrics(args.value("--outline").value_or("height+width")));
  return c;
}

Result<LearnedLibrary> open_learned_library(const std::string& path, const Args& args) {
  TS_ASSIGN_OR_RETURN(MetricChoice choice, metric_flags(args));
  LearnedLibrary out;
  // A query reads a part of the library: damage is reported by the read that meets it (page
  // checks, blob CRCs) instead of reading the whole file first.
  TS_ASSIGN_OR_RETURN(out.store, io::SqliteLibrary::open(path, io::LibraryAccess::kReadOnly, io::IntegrityCheck::kOnRead));
  auto model = load_library_model(*out.store, choice.set, choice.options);
  if (!model.ok()) return model.status().with_context(path);
  out.model = std::move(*model);
  return out;
}

Result<std::shared_ptr<const ModelSource>> model_source(const Args& args, unsigned threads) {
  if (args.value("--model") && args.value("--library")) return Status(ErrorCode::kInvalidArgument, "--model and --library exclude each other");
  if (auto path = args.value("--model")) {
    TS_ASSIGN_OR_RETURN(Model m, load_model(*path));
    return std::shared_ptr<const ModelSource>(std::make_shared<const HeldModel>(std::make_shared<const Model>(std::move(m))));
  }
  const auto path = args.value("--library");
  if (!path) return std::shared_ptr<const ModelSource>();
  TS_ASSIGN_OR_RETURN(const long max_pairs, count_flag(args, "--max-pairs", 1, 1L << 40, static_cast<long>(LibraryLearningOptions{}.max_pairs)));
  TS_ASSIGN_OR_RETURN(LearnedLibrary library, open_learned_library(*path, args));
  NeighbourhoodOptions near;
  near.query.threads = threads;
  auto source = library_model_source(std::shared_ptr<const LibraryStore>(std::move(library.store)), std::move(library.model),
                                     static_cast<std::size_t>(max_pairs), near, threads);
  if (!source.ok()) return source.status().with_context(*path);
  return std::move(*source);
}

Result<QueryTarget> load_query_target(const Args& args) {
  QueryTarget out;
  if (auto path = args.value("--model")) {
    TS_ASSIGN_OR_RETURN(out.model, load_model(*path));
  } else {
    TS_ASSIGN_OR_RETURN(out.library, open_learned_library(*args.value("--library"), args));
  }
  return out;
}

Result<long> count_flag(const Args& args, const std::string& flag, long lo, long hi, long absent) {
  const auto v = args.value(flag);
  if (!v) return absent;
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v->c_str(), &end, 10);
  if (end == v->c_str() || *end != 0 || errno != 0 || n < lo || n > hi) {
    return Status(ErrorCode::kInvalidArgument, flag + " needs a count " + std::to_string(lo) + ".." + std::to_string(hi));
  }
  return n;
}

Result<bridge::GroupDecisions> group_decisions_flags(const Args& args, const Model* model) {
  bridge::GroupDecisions d;
  d.sort = args.has("--sort");
  d.multistep = args.has("--multistep");
  if (d.multistep && !d.sort) return Status(ErrorCode::kInvalidArgument, "--multistep goes with --sort");
  if (auto missing = args.value("--replace")) {
    auto names = bridge::parse_function_list(*missing);
    if (!names.ok()) return Status(ErrorCode::kInvalidArgument, "--replace needs FUNCTION[,FUNCTION…]: " + names.status().message());
    d.replace = std::move(*names);
  }
  if ((args.value("--strategy") || args.value("--top")) && d.replace.empty()) {
    return Status(ErrorCode::kInvalidArgument, "--strategy and --top go with --replace");
  }
  TS_ASSIGN_OR_RETURN(d.strategy, parse_strategy(args.value("--strategy").value_or("weighted").c_str()));
  TS_ASSIGN_OR_RETURN(const long top, count_flag(args, "--top", 1, 1 << 20, 5));
  d.top = static_cast<std::size_t>(top);
  TS_RETURN_IF_ERROR(bridge::check_group_decisions(d, model));
  return d;
}

Result<unsigned> threads_flag(const Args& args) {
  TS_ASSIGN_OR_RETURN(const long n, count_flag(args, "--threads", 0, 1024, 0));
  return static_cast<unsigned>(n);
}

Result<LibraryQueryOptions> library_query_flags(const Args& args, unsigned threads) {
  LibraryQueryOptions o;
  o.threads = threads;
  o.exact = args.has("--exact");
  TS_ASSIGN_OR_RETURN(const long candidates, count_flag(args, "--candidates", 1, 1 << 20, static_cast<long>(o.candidates)));
  TS_ASSIGN_OR_RETURN(const long probes, count_flag(args, "--probes", 1, 1 << 16, 0));
  o.candidates = static_cast<std::size_t>(candidates);
  o.neighbours = args.value("--candidates") ? o.candidates : o.neighbours;
  o.probes = static_cast<std::size_t>(probes);
  return o;
}

int fail(const Status& status) {
  std::cerr << "turnstyle: " << status.to_string() << '\n';
  return status.code() == ErrorCode::kInvalidArgument ? 2 : 1;
}

int usage_error(const std::string& message) {
  std::cerr << "turnstyle: " << message << " (see turnstyle --help)\n";
  return 2;
}

}  // namespace turnstyle::cli
