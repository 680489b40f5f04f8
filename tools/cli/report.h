// Internal to the turnstyle CLI: the demo's HTML report with inline SVG figures.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "experiments.h"
#include "turnstyle/mesh.h"
#include "turnstyle/reeb.h"
#include "turnstyle/skeleton.h"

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

struct DemoReport {
  ReebFigure reeb;
  ChessExperiment chess_outline, chess_3d;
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

}  // namespace turnstyle::cli
