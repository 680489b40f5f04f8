// The JSON documents of turnstyle's results, as the CLI prints them with --json and the Python
// module returns them as dictionaries (one builder for both, so that they cannot drift apart).
// Built on nlohmann::json; a build-tree library (not installed: the installed C++ API returns
// the structures themselves, the C API its own JSON).
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "turnstyle/decide/model.h"
#include "turnstyle/decide/style.h"
#include "turnstyle/mesh/repair.h"
#include "turnstyle/mesh/validate.h"
#include "turnstyle/reeb/reeb.h"
#include "turnstyle/reeb/skeleton.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/store/library_index.h"
#include "turnstyle/store/library_model.h"

namespace turnstyle::json {

/// [x, y, z].
nlohmann::json vec3(const Eigen::Vector3d& v);

/// The validation report (`info --json`'s "report").
nlohmann::json mesh_report(const MeshReport& report);

/// What a repair did and what it left (`info --json`'s "repair", without the bounding sphere).
nlohmann::json repair_report(const RepairedMesh& repaired);

/// Axis, height, symmetry score and curve (`analyze --outline --json`'s "outline").
nlohmann::json outline(const Outline& outline);

/// Nodes, edges, loops, critical counts and the Reeb skeleton's polylines (`analyze --reeb`).
nlohmann::json reeb(const ReebGraph& graph, const ReebSkeleton& skeleton);

/// Joints, bones and segment sizes of the §5.5 skeleton (`analyze --reeb`'s "skeleton").
nlohmann::json skeleton(const Skeleton& skeleton);

/// Per metric: name, TCF (null when undefined), σ and weight (`train --json`, `library learn --json`).
nlohmann::json metrics(const Model& model);

/// `train --json`: the model written to `model_path` (`bytes` long).
nlohmann::json training(const std::string& model_path, const Model& model, std::size_t bytes);
/// Which distance each side of the likelihoods reads: {"function": {"learned", "triples",
/// "rate", "fallback_rate", "reads"}, "style": {…}} ("reads": "function metric" / "style
/// metric" when learned, else "D_f").
nlohmann::json label_metric(const LabelMetric& metric);
/// What training with a prior model carried (`train --prior`): {"path", "learned_on": the prior's
/// sets, "carried_function", "carried_style"}.
nlohmann::json prior(const std::string& prior_path, const Model& prior, const CarriedSides& carried);
/// The same in one line: which metrics were carried from where (learned on which sets).
std::string prior_line(const std::string& prior_path, const Model& prior, const CarriedSides& carried);
/// One line saying what label_metric says (for text outputs).
std::string label_metric_line(const LabelMetric& metric);

/// `library learn --json`: what was learned from the library at `library_path`.
nlohmann::json learned(const std::string& library_path, const LibraryModel& model);

/// `library info --json`: counts of the library at `library_path` (`bytes` on disk).
nlohmann::json library_summary(const std::string& library_path, int schema_version, std::uintmax_t bytes, const LibrarySummary& summary);
/// How a library query chose the shapes it compared (`classify --library`'s results[i].search,
/// `replace --library`'s search): {"indexed", "lists", "entries", "candidates", "note"}.
nlohmann::json library_search(const LibrarySearch& search);
/// The same as one line of text, for stderr.
std::string library_search_line(const LibrarySearch& search);
/// What `library learn` built: {"entries", "lists", "dimensions", "sample"}, null for no index.
nlohmann::json index_summary(const std::optional<LibraryIndexSummary>& index);
/// `library info`'s "indexes": [{"name", "entries", "lists", "dimensions", "stale"}].
nlohmann::json library_indexes(const std::vector<LibraryIndexReport>& indexes);

/// One classified shape (`classify --json`'s results[i]): labels, how each was reached, and the
/// determined likelihoods by name.
nlohmann::json classification(const std::string& path, const Classification& c, const std::vector<std::string>& style_names,
                              const std::vector<std::string>& function_names);

/// `sort --json`: one assignment per shape of `paths`, which are the shapes `first`, `first`+1, …
/// of the sorted problem; `given` are the labels the problem was given (a given label is
/// reported as "given").
nlohmann::json sort_result(const std::vector<std::string>& paths, std::size_t first, const SortResult& sorted,
                           const std::vector<ShapeLabel>& given, const std::vector<std::string>& style_names,
                           const std::vector<std::string>& function_names, bool multistep);

/// `replace --json`: the first `top` candidates (with their library ids when `with_ids`).
nlohmann::json replacement(const std::string& missing, ReplacementStrategy strategy, const std::vector<LibraryCandidate>& ranked,
                           std::size_t top, bool with_ids);

}  // namespace turnstyle::json
