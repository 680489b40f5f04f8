// Internal to the turnstyle CLI: the demo's HTML report with inline SVG figures.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "experiments.h"
#include "turnstyle/mesh/mesh.h"
#include "turnstyle/reeb/reeb.h"
#include "turnstyle/reeb/skeleton.h"

namespace turnstyle::cli {

/// The Reeb graph of a shape's ADF and its §5.5 skeleton, for the skeleton/segmentation figure.
struct ReebFigure {
  Mesh mesh;
  double t = 0;
  ReebGraph graph;
  Skeleton skeleton;
};

/// Reeb graph of the ADF at `t` on the built-in tentacles shape (four protrusions) and its
/// joint/bone skeleton with one refinement.
Result<ReebFigure> tentacles_reeb_figure(double t);

/// One group of the demo's live session: its scans streamed by the simulator through the
/// loopback link into the SessionLoop with the real Processor and a model; the JSON lines it
/// gave, and how many labels match the truth in the scans' names.
struct LiveGroup {
  std::string title;                     ///< what the group is, e.g. "16 chess pieces of 4 sets, unnamed"
  std::vector<std::string> names;        ///< per scan id − 1: its source (manifest path)
  std::vector<std::string> scan_lines;   ///< per scan, in scan id order
  std::vector<std::string> decisions;    ///< group_sort / group_replace lines
  int classified_right = 0;              ///< scans whose own (independent) labels are right
  int sorted_right = 0;                  ///< scans the group_sort / the replace sort labelled right
  double decision_ms = 0;                ///< from the group's last scan result to its last decision line
};

struct DemoReport {
  std::vector<LiveGroup> live;
  ReebFigure reeb;
  ChessExperiment chess_outline, chess_3d;
  Eigen::MatrixXd outline_distances;  ///< the heatmap's: label_free_distances of chess_outline's model
  TeethExperiment teeth;
  std::vector<std::pair<std::string, double>> timings;  ///< step → seconds
  std::string command;
};

/// Writes `dir`/index.html: the summary, the outline curves per set (Table 7.2), the D_f
/// heatmap (Figure 7.14), the mismatch tables (Tables 7.3/7.4/7.11/7.12) beside the thesis's
/// means, the consistency weights per descriptor (Figure 7.25), the teeth TCF per training
/// subset (Table 7.10), a replacement ranking (Figure 7.17) and the Reeb segmentation and
/// skeleton of a shape's ADF (§2.2, §5.5). Every figure is an <svg> with
/// class "figure".
Status write_report(const std::filesystem::path& dir, const DemoReport& report);

/// The report of `experiment chess --report DIR` for anyone's data.
struct ChessReport {
  const ChessExperiment* experiment = nullptr;
  Eigen::MatrixXd distances;  ///< the heatmap's (label_free_distances, or D_f of every label)
  std::string data, command;
};
/// Writes `dir`/index.html: the outline curves in a grid of sets × functions (with outline
/// metrics), the distance heatmap, the function confusion matrix and the mismatch table of
/// each assignment, and every scan's verdict. Figures are <svg class="figure">.
Status write_chess_report(const std::filesystem::path& dir, const ChessReport& report);

/// The report of `experiment teeth --report DIR`.
struct TeethReport {
  const TeethExperiment* experiment = nullptr;
  std::string data, command;
};
/// Writes `dir`/index.html: D_f's heatmap, its consistency weights, the TCF per training
/// subset, the tooth-type confusion of each style sorted as a new patient, the replacement
/// hits and an example ranking, and every scan's verdict.
Status write_teeth_report(const std::filesystem::path& dir, const TeethReport& report);

}  // namespace turnstyle::cli
