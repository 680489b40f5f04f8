// turnstyle's shapes in Python: features as versioned blobs, models (train, classify, sort,
// replace) and shape libraries (SQLite), with the CLI's JSON documents as dictionaries.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bindings.h"
#include "results_json.h"
#include "turnstyle/base/checksum.h"
#include "turnstyle/base/limits.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/decide/model_source.h"
#include "turnstyle/io/manifest.h"
#include "turnstyle/io/mesh_features.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/io/model_file.h"
#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/store/library.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/store/library_neighbourhood.h"

namespace turnstyle::python {
namespace {

namespace fs = std::filesystem;

/// The metric set and feature options of the CLI's `--descriptors D [--spectral]`.
struct MetricChoice {
  MetricSet set = MetricSet::kAll;
  FeatureOptions options;
};
MetricChoice metric_choice(const std::string& descriptors, bool spectral) {
  const MetricSet set = value_of(parse_metric_set(descriptors));
  return {set, metric_feature_options(set, spectral)};
}

py::bytes bytes_of(const std::vector<std::uint8_t>& v) { return {reinterpret_cast<const char*>(v.data()), v.size()}; }

std::span<const std::uint8_t> span_of(const std::string& s) { return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}; }

/// Features of mesh files, each read as the CLI reads it (a .gltf may use buffers beside it).
std::vector<ShapeFeatures> file_features(const std::vector<std::string>& files, const FeatureOptions& options, unsigned threads) {
  return value_of(without_gil([&] {
    return io::features_of_meshes(
        files.size(), [&](std::size_t i) { return io::read_mesh(files[i]); }, [&](std::size_t i) { return files[i]; }, options, threads);
  }));
}

std::vector<std::string> paths_of(const std::vector<io::ManifestEntry>& entries) {
  std::vector<std::string> out;
  for (const io::ManifestEntry& e : entries) out.push_back(e.file.string());
  return out;
}

/// A library opened for queries with what `library learn` kept for these options.
struct LearnedLibrary {
  std::unique_ptr<io::SqliteLibrary> store;
  LibraryModel model;
};
/// A library query's options from the keyword arguments (0 = the default candidates / probes;
/// `replacement`: candidates are per patient shape, as `replace --candidates`).
LibraryQueryOptions search_options(unsigned threads, bool exact, std::size_t candidates, std::size_t probes, bool replacement) {
  LibraryQueryOptions o;
  o.threads = threads;
  o.exact = exact;
  o.probes = probes;
  if (candidates > 0) (replacement ? o.neighbours : o.candidates) = candidates;
  return o;
}

LearnedLibrary open_learned(const fs::path& path, const MetricChoice& choice) {
  return value_of(without_gil([&]() -> Result<LearnedLibrary> {
    LearnedLibrary out;
    TS_ASSIGN_OR_RETURN(out.store, io::SqliteLibrary::open(path, io::LibraryAccess::kReadOnly, io::IntegrityCheck::kOnRead));
    auto model = load_library_model(*out.store, choice.set, choice.options);
    if (!model.ok()) return model.status().with_context(path.string());
    out.model = std::move(*model);
    return out;
  }));
}

void one_of_model_or_library(const std::optional<fs::path>& model, const std::optional<fs::path>& library, const char* what) {
  if (model.has_value() == library.has_value()) {
    raise_status(Status(ErrorCode::kInvalidArgument, std::string(what) + " needs model= or library= (one of them)"));
  }
}

/// A shape library in SQLite (turnstyle::store), as `turnstyle library` keeps it.
class Library {
 public:
  Library(const fs::path& path, bool create, bool read_only) : path_(path.string()) {
    if (create && read_only) raise_status(Status(ErrorCode::kInvalidArgument, "a library cannot be created read-only"));
    const io::LibraryAccess access = create ? io::LibraryAccess::kCreate : read_only ? io::LibraryAccess::kReadOnly : io::LibraryAccess::kReadWrite;
    store_ = value_of(without_gil([&] { return io::SqliteLibrary::open(path, access); }));
  }

  io::SqliteLibrary& store() {
    if (!store_) raise_status(Status(ErrorCode::kInvalidArgument, "library " + path_ + " is closed"));
    return *store_;
  }

  py::object info() {
    io::SqliteLibrary& s = store();
    const LibrarySummary summary = value_of(without_gil([&] { return summarize(s); }));
    std::error_code ec;
    const auto bytes = fs::file_size(path_, ec);
    std::vector<std::string> keys;
    for (const auto& [key, n] : summary.by_options) keys.push_back(key);
    const std::vector<LibraryIndexReport> indexes = value_of(without_gil([&] { return describe_library_indexes(s, keys); }));
    nlohmann::json out = json::library_summary(path_, s.schema_version(), ec ? 0 : bytes, summary);
    out["indexes"] = json::library_indexes(indexes);
    return to_python(out);
  }

  bool contains(const std::string& sha256, const std::string& descriptors, bool spectral) {
    const MetricChoice choice = metric_choice(descriptors, spectral);
    io::SqliteLibrary& s = store();
    return value_of(s.find(sha256, choice.options)) != 0;
  }

  /// One LibraryShape from a feature blob (its options are the blob's).
  static LibraryShape shape_of(const std::string& source, const std::string& sha256, const std::string& blob, const std::string& style,
                               const std::string& function) {
    FeatureBlob decoded = value_of(deserialize_features(span_of(blob)));
    return {0, source, sha256, style, function, decoded.options, std::move(decoded.features)};
  }

  std::int64_t add(const std::string& source, const std::string& sha256, py::bytes blob, const std::string& style, const std::string& function) {
    LibraryShape shape = shape_of(source, sha256, blob, style, function);
    io::SqliteLibrary& s = store();
    return value_of(without_gil([&]() -> Result<std::int64_t> {
      LibraryIndexer indexer(s);  // a learned library's signature indexes take the new shape
      TS_RETURN_IF_ERROR(indexer.annotate(shape));
      return s.add(shape);
    }));
  }

  std::vector<std::int64_t> add_all(const std::vector<py::dict>& rows) {
    std::vector<LibraryShape> shapes;
    for (const py::dict& r : rows) {
      auto text = [&](const char* key) { return r.contains(key) ? r[key].cast<std::string>() : std::string(); };
      if (!r.contains("source") || !r.contains("sha256") || !r.contains("features")) {
        raise_status(Status(ErrorCode::kInvalidArgument, "add_all: every row needs source, sha256 and features"));
      }
      shapes.push_back(shape_of(text("source"), text("sha256"), r["features"].cast<std::string>(), text("style"), text("function")));
    }
    io::SqliteLibrary& s = store();
    return value_of(without_gil([&]() -> Result<std::vector<std::int64_t>> {
      LibraryIndexer indexer(s);
      for (LibraryShape& shape : shapes) TS_RETURN_IF_ERROR(indexer.annotate(shape));
      return s.add_all(shapes);
    }));
  }

  py::object learn(const std::string& descriptors, bool spectral, std::size_t max_pairs, unsigned threads, const std::string& outline_name,
                   bool index) {
    const MetricChoice choice = metric_choice(descriptors, spectral);
    const OutlineMetrics outline = value_of(parse_outline_metrics(outline_name));
    io::SqliteLibrary& s = store();
    std::optional<LibraryIndexSummary> built;
    const LibraryModel model = value_of(without_gil([&]() -> Result<LibraryModel> {
      LibraryLearningOptions options;
      options.model = {.metrics = choice.set, .threads = threads, .outline = outline};
      options.max_pairs = max_pairs;
      auto learned = learn_library_model(s, choice.options, options);
      if (!learned.ok()) return learned.status().with_context(path_);
      TS_RETURN_IF_ERROR(save_library_model(s, *learned));
      if (index) {
        auto summary = build_library_index(s, *learned);
        if (!summary.ok()) return summary.status().with_context(path_ + ": the signature index");
        built = *summary;
      }
      return learned;
    }));
    nlohmann::json out = json::learned(path_, model);
    out["index"] = json::index_summary(built);
    return to_python(out);
  }

  py::dict merge(const fs::path& other) {
    io::SqliteLibrary& s = store();
    const LibraryMergeCounts counts = value_of(without_gil([&]() -> Result<LibraryMergeCounts> {
      TS_ASSIGN_OR_RETURN(auto from, io::SqliteLibrary::open(other, io::LibraryAccess::kReadOnly, io::IntegrityCheck::kOnRead));
      LibraryIndexer indexer(s);
      return merge_library(*from, s, 256, [&](LibraryShape& shape) { return indexer.annotate(shape); });
    }));
    py::dict out;
    out["library"] = other.string();
    out["added"] = counts.added;
    out["skipped"] = counts.skipped;
    return out;
  }

  void close() { store_.reset(); }
  const std::string& path() const { return path_; }
  int schema_version() { return store().schema_version(); }

 private:
  std::string path_;
  std::unique_ptr<io::SqliteLibrary> store_;
};

}  // namespace

namespace {

/// Manifests and input digests.
void bind_manifests(py::module_& m) {
  m.def(
      "read_manifest",
      [](const fs::path& path) {
        py::list out;
        for (const io::ManifestEntry& e : value_of(io::read_manifest(path))) {
          py::dict row;
          row["path"] = e.path;
          row["file"] = e.file.string();
          row["source"] = io::library_source(e.file);
          row["style"] = e.style;
          row["function"] = e.function;
          row["line"] = e.line;
          out.append(std::move(row));
        }
        return out;
      },
      py::arg("path"),
      "The rows of a manifest (path,style,function): dicts with 'path' as written, 'file' resolved against the "
      "manifest's folder, 'source' as a library records it (absolute, canonical), 'style', 'function', 'line'.");
  m.def(
      "sha256_file",
      [](const fs::path& path) {
        return value_of(without_gil([&]() -> Result<std::string> {
          TS_ASSIGN_OR_RETURN(std::vector<std::uint8_t> bytes, io::read_file_bytes(path, Limits().max_input_bytes));
          return hex_digest(sha256(bytes));
        }));
      },
      py::arg("path"), "The SHA-256 of a file's bytes as 64 lowercase hex digits (what a library records of an input).");
}

/// Feature blobs of meshes and files, and the options they are computed with.
void bind_features(py::module_& m) {
  m.def(
      "features",
      [](const VertexArray& V, const FaceArray& F, const std::string& descriptors, bool spectral) {
        const Mesh mesh = mesh_of(V, F);
        FeatureOptions options = metric_choice(descriptors, spectral).options;
        options.threads = 1;
        const ShapeFeatures f = value_of(without_gil([&] { return Processor(options).features(mesh); }));
        return bytes_of(serialize_features(f, options));
      },
      py::arg("V"), py::arg("F"), py::arg("descriptors") = "all", py::arg("spectral") = false,
      "The features of a shape (prepare, outline curve, 3D descriptors, ShapeDNA with spectral=True) as a versioned, "
      "checksummed blob: what a library stores and file_features returns.");
  m.def(
      "file_features",
      [](const fs::path& path, const std::string& descriptors, bool spectral) {
        const FeatureOptions options = metric_choice(descriptors, spectral).options;
        const std::vector<std::uint8_t> bytes = value_of(without_gil([&] { return io::read_file_bytes(path, Limits().max_input_bytes); }));
        std::vector<ShapeFeatures> f = file_features({path.string()}, options, 1);
        py::dict out;
        out["sha256"] = hex_digest(sha256(bytes));
        out["features"] = bytes_of(serialize_features(f.front(), options));
        out["options"] = feature_options_key(options);
        return out;
      },
      py::arg("path"), py::arg("descriptors") = "all", py::arg("spectral") = false,
      "What `turnstyle library add` computes of one file: {'sha256', 'features' (blob), 'options' (the options key)}.");
  m.def(
      "feature_options",
      [](py::bytes blob) {
        const std::string b = blob;
        return feature_options_key(value_of(deserialize_features(span_of(b))).options);
      },
      py::arg("blob"), "The feature options key a feature blob was computed with (turnstyle.Error for a damaged blob).");
  m.def(
      "options_key", [](const std::string& descriptors, bool spectral) { return feature_options_key(metric_choice(descriptors, spectral).options); },
      py::arg("descriptors") = "all", py::arg("spectral") = false,
      "The feature options key (as `turnstyle library info` lists them) of the features computed for these metrics.");
}

/// Models and independent labels (§7.2.1): train, classify.
void bind_decisions(py::module_& m) {
  m.def(
      "train",
      [](const fs::path& output, std::optional<fs::path> manifest, std::optional<fs::path> library, const std::string& descriptors,
         bool spectral, unsigned threads, const std::string& outline_name, std::optional<fs::path> prior_path) {
        if (manifest.has_value() == library.has_value()) {
          raise_status(Status(ErrorCode::kInvalidArgument, "train needs manifest= or library= (one of them)"));
        }
        const MetricChoice choice = metric_choice(descriptors, spectral);
        const OutlineMetrics outline = value_of(parse_outline_metrics(outline_name));
        std::vector<TrainingShape> shapes;
        if (library) {
          shapes = value_of(without_gil([&]() -> Result<std::vector<TrainingShape>> {
            TS_ASSIGN_OR_RETURN(auto store, io::SqliteLibrary::open(*library, io::LibraryAccess::kReadOnly));
            return training_shapes(*store, choice.options);
          }));
        } else {
          const std::vector<io::ManifestEntry> entries = value_of(io::read_manifest(*manifest));
          std::vector<ShapeFeatures> features = file_features(paths_of(entries), choice.options, threads);
          for (std::size_t i = 0; i < entries.size(); ++i) shapes.push_back({entries[i].path, entries[i].style, entries[i].function, std::move(features[i])});
        }
        std::optional<Model> prior;
        if (prior_path) prior = value_of(without_gil([&] { return io::read_model_file(*prior_path); }));
        CarriedSides carried;
        const Model model = value_of(without_gil([&]() -> Result<Model> {
          std::vector<Eigen::MatrixXd> metrics;
          TS_ASSIGN_OR_RETURN(Model m, train_model(std::move(shapes), choice.options, {.metrics = choice.set, .threads = threads, .outline = outline},
                                                   prior ? &metrics : nullptr));
          if (!prior) return m;
          TS_ASSIGN_OR_RETURN(carried, carry_model_label_metric(m, metrics, *prior));
          return m;
        }));
        const std::vector<std::uint8_t> bytes = serialize(model);
        check(io::write_file_bytes(output, bytes));
        nlohmann::json doc = json::training(output.string(), model, bytes.size());
        if (prior) doc["prior"] = json::prior(prior_path->string(), *prior, carried);
        return to_python(doc);
      },
      py::arg("output"), py::kw_only(), py::arg("manifest") = py::none(), py::arg("library") = py::none(), py::arg("descriptors") = "all",
      py::arg("spectral") = false, py::arg("threads") = 0, py::arg("outline") = "height+width", py::arg("prior") = py::none(),
      "Trains a model (thesis §7.3.1) from a manifest's files or a library's labelled shapes and writes it to `output`; "
      "outline='height' compares outlines at unit height only (the thesis), the default adds their CTIW at unit width; "
      "prior=MODEL: where the labels learn no function or style metric, the prior model's carried to these shapes "
      "(`turnstyle train --prior`). Returns what `turnstyle train --json` prints.");
  m.def(
      "classify",
      [](const std::vector<fs::path>& mesh_paths, std::optional<fs::path> model, std::optional<fs::path> library,
         const std::string& descriptors, bool spectral, std::vector<std::string> functions, unsigned threads, bool exact,
         std::size_t candidates, std::size_t probes) {
        std::vector<std::string> meshes;
        for (const fs::path& p : mesh_paths) meshes.push_back(p.string());
        one_of_model_or_library(model, library, "classify");
        if (!functions.empty() && !library) raise_status(Status(ErrorCode::kInvalidArgument, "classify: functions= is a prefilter of library="));
        nlohmann::json results = nlohmann::json::array();
        nlohmann::json label_metric;
        if (model) {
          const Model m = value_of(without_gil([&] { return io::read_model_file(*model); }));
          label_metric = json::label_metric(m.label_metric);
          const std::vector<ShapeFeatures> features = file_features(meshes, m.features, threads);
          for (std::size_t i = 0; i < meshes.size(); ++i) {
            const Classification c = value_of(without_gil([&] { return classify(m, features[i]); }));
            results.push_back(json::classification(meshes[i], c, m.style_names, m.function_names));
          }
        } else {
          const LearnedLibrary l = open_learned(*library, metric_choice(descriptors, spectral));
          label_metric = json::label_metric(l.model.metric.label_metric);
          const std::vector<ShapeFeatures> features = file_features(meshes, l.model.metric.features, threads);
          for (std::size_t i = 0; i < meshes.size(); ++i) {
            const LibraryClassification c =
                value_of(without_gil([&] { return classify_in_library(*l.store, l.model, features[i], search_options(threads, exact, candidates, probes, false), functions); }));
            nlohmann::json r = json::classification(meshes[i], c.classification, c.style_names, c.function_names);
            r["nearest"] = {{"id", c.nearest_id}, {"source", c.nearest_source}};
            r["search"] = json::library_search(c.search);
            results.push_back(std::move(r));
          }
        }
        return to_python({{"version", 1}, {"label_metric", label_metric}, {"results", results}});
      },
      py::arg("meshes"), py::kw_only(), py::arg("model") = py::none(), py::arg("library") = py::none(), py::arg("descriptors") = "all",
      py::arg("spectral") = false, py::arg("functions") = std::vector<std::string>(), py::arg("threads") = 0, py::arg("exact") = false,
      py::arg("candidates") = 0, py::arg("probes") = 0,
      "Independent style and function labels with their likelihoods (thesis §7.2.1) of mesh files, against a model file "
      "or a learned library (descriptors/spectral choose the library's learned model; functions= reads only those "
      "functions' shapes; through its signature index the `candidates` (0: 1024) nearest shapes among `probes` lists are "
      "compared, every shape with exact=True): what `turnstyle classify --json` prints.");
}

/// Labels under the uniqueness constraint (§7.2.2) and replacement candidates (§7.3.2).
void bind_assignments(py::module_& m) {
  m.def(
      "sort",
      [](const fs::path& manifest, std::optional<fs::path> model, std::optional<fs::path> library, const std::string& descriptors,
         bool spectral, std::size_t max_pairs, bool multistep, unsigned threads) {
        one_of_model_or_library(model, library, "sort");
        // As `turnstyle sort`: a model file, or a library seen from the batch (its index's styles
        // nearest to it that fit in max_pairs pairs; without an index held whole, within them).
        std::shared_ptr<const ModelSource> source;
        if (model) {
          source = std::make_shared<const HeldModel>(std::make_shared<const Model>(value_of(without_gil([&] { return io::read_model_file(*model); }))));
        } else {
          LearnedLibrary l = open_learned(*library, metric_choice(descriptors, spectral));
          NeighbourhoodOptions near;
          near.query.threads = threads;
          source = value_of(without_gil([&] {
            return library_model_source(std::shared_ptr<const LibraryStore>(std::move(l.store)), std::move(l.model), max_pairs, near, threads);
          }));
        }
        const std::vector<io::ManifestEntry> entries = value_of(io::read_manifest(manifest));
        std::vector<std::string> paths, styles, functions;
        for (const io::ManifestEntry& e : entries) {
          paths.push_back(e.path);
          styles.push_back(e.style);
          functions.push_back(e.function);
        }
        const std::vector<ShapeFeatures> features = file_features(paths_of(entries), source->metric().features, threads);
        const std::shared_ptr<const Model> held = value_of(without_gil([&] { return source->model_for(features, ModelUse::kPairwise); }));
        const Model& m = *held;
        const ModelSort sorted = value_of(without_gil([&] { return sort_with_model(m, features, styles, functions, multistep, threads); }));
        nlohmann::json result = json::sort_result(paths, m.size(), sorted.sorted, sorted.given, sorted.style_names, m.function_names, multistep);
        result["label_metric"] = json::label_metric(m.label_metric);
        return to_python(result);
      },
      py::arg("manifest"), py::kw_only(), py::arg("model") = py::none(), py::arg("library") = py::none(), py::arg("descriptors") = "all",
      py::arg("spectral") = false, py::arg("max_pairs") = 100000, py::arg("multistep") = false, py::arg("threads") = 0,
      "Labels of a manifest's shapes under the uniqueness constraint (thesis §7.2.2; multistep: §7.2.2.1), the model's "
      "shapes as the training set — or a learned library's: through its signature index the styles nearest to the "
      "batch that fit in max_pairs pairs, without one every labelled shape within them: what `turnstyle sort --json` prints.");
  m.def(
      "replace",
      [](const fs::path& patient, const std::string& missing, std::optional<fs::path> model, std::optional<fs::path> library,
         const std::string& descriptors, bool spectral, const std::string& strategy, std::size_t top, unsigned threads, bool exact,
         std::size_t candidates, std::size_t probes) {
        one_of_model_or_library(model, library, "replace");
        const ReplacementStrategy how = value_of(parse_strategy(strategy.c_str()));
        if (top == 0) raise_status(Status(ErrorCode::kInvalidArgument, "replace: top must be at least 1"));
        const std::vector<io::ManifestEntry> entries = value_of(io::read_manifest(patient));
        std::vector<std::string> functions;
        for (const io::ManifestEntry& e : entries) functions.push_back(e.function);
        std::vector<LibraryCandidate> ranked;
        LibrarySearch search;
        if (model) {
          const Model m = value_of(without_gil([&] { return io::read_model_file(*model); }));
          const std::vector<ShapeFeatures> features = file_features(paths_of(entries), m.features, threads);
          ranked = value_of(without_gil([&] { return replace_from_model(m, features, functions, missing, how); }));
        } else {
          const LearnedLibrary l = open_learned(*library, metric_choice(descriptors, spectral));
          const std::vector<ShapeFeatures> features = file_features(paths_of(entries), l.model.metric.features, threads);
          ranked = value_of(without_gil([&] {
            return replace_from_library(*l.store, l.model, features, functions, missing, how, top, search_options(threads, exact, candidates, probes, true),
                                        &search);
          }));
        }
        if (ranked.empty()) {
          raise_status(Status(ErrorCode::kNotFound, "replace: no style has a '" + missing +
                                                        "' together with one of the patient's functions, so no candidate can be ranked"));
        }
        nlohmann::json result = json::replacement(missing, how, ranked, top, library.has_value());
        if (library) result["search"] = json::library_search(search);
        return to_python(result);
      },
      py::arg("patient"), py::arg("missing"), py::kw_only(), py::arg("model") = py::none(), py::arg("library") = py::none(),
      py::arg("descriptors") = "all", py::arg("spectral") = false, py::arg("strategy") = "weighted", py::arg("top") = 5,
      py::arg("threads") = 0, py::arg("exact") = false, py::arg("candidates") = 0, py::arg("probes") = 0,
      "Donor styles ranked for a patient's missing function (thesis §7.3.2, §7.5.3), from a model file or a learned "
      "library (through its signature index: the styles of each patient shape's `candidates` (0: 32) nearest shapes; "
      "every style with exact=True): what `turnstyle replace --json` prints.");
}

/// turnstyle.Library: the SQLite shape library.
void bind_library(py::module_& m) {
  py::class_<Library>(m, "Library", "A shape library in SQLite, as `turnstyle library` keeps it (docs/library.md).")
      .def(py::init<const fs::path&, bool, bool>(), py::arg("path"), py::kw_only(), py::arg("create") = false, py::arg("read_only") = false,
           "Opens the library at `path` (create=True makes a missing or empty file one; read_only=True never writes). "
           "turnstyle.Error for a missing, foreign, newer or damaged file.")
      .def_property_readonly("path", &Library::path)
      .def_property_readonly("schema_version", &Library::schema_version)
      .def("info", &Library::info, "Counts by style, function and feature options: what `turnstyle library info --json` prints.")
      .def("contains", &Library::contains, py::arg("sha256"), py::arg("descriptors") = "all", py::arg("spectral") = false,
           "Whether a shape of this input (SHA-256 of its bytes) computed with these options is stored.")
      .def("add", &Library::add, py::arg("source"), py::arg("sha256"), py::arg("features"), py::arg("style") = "", py::arg("function") = "",
           "Stores one shape (a feature blob, as features() or file_features() return) durably; returns its id. "
           "turnstyle.Error(invalid_argument) when the same input with the same options is stored.")
      .def("add_all", &Library::add_all, py::arg("rows"),
           "Stores many shapes in one transaction, all or none: rows are dicts with source, sha256, features and optionally "
           "style and function. Returns the ids in order.")
      .def("learn", &Library::learn, py::arg("descriptors") = "all", py::arg("spectral") = false, py::arg("max_pairs") = 100000,
           py::arg("threads") = 0, py::arg("outline") = "height+width", py::arg("index") = true,
           "Learns and keeps the consistency weights and σ's (outline= as for train), then (index=True) builds the signature "
           "index the queries read: what `turnstyle library learn --json` prints.")
      .def("merge", &Library::merge, py::arg("other"),
           "Adds the shapes of the library file `other` that this one does not hold (`turnstyle library merge`).")
      .def("close", &Library::close, "Closes the file (further calls raise turnstyle.Error).")
      .def("__enter__", [](Library& l) -> Library& { return l; })
      .def("__exit__", [](Library& l, py::args) { l.close(); });
}

}  // namespace

void bind_shapes(py::module_& m) {
  bind_manifests(m);
  bind_features(m);
  bind_decisions(m);
  bind_assignments(m);
  bind_library(m);
}

}  // namespace turnstyle::python
