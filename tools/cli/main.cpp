// The turnstyle command-line program.
#include <algorithm>
#include <iostream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "cli.h"
#include "experiments.h"
#include "turnstyle/base/version.h"
#include "turnstyle/bridge/freed_memory.h"
#include "turnstyle/bridge/usb.h"

namespace {

/// One entry of the help: the command word(s) it documents and its text (usage lines, then
/// what it does). `turnstyle --help` prints them all; `turnstyle COMMAND --help` its own.
struct Usage {
  std::string_view commands;  ///< space-separated
  std::string_view text;
};

constexpr std::string_view kHeader = R"(turnstyle — scanner-side shape analysis

usage: turnstyle COMMAND [ARGS]   (turnstyle COMMAND --help: that command alone)

commands:
)";

constexpr Usage kUsages[] = {
    {"info", R"(  info MESH [--json] [--weld TOL]
        counts, bounds, components, boundary loops, genus, problems found and what
        repair would do. MESH is a .glb/.gltf/.drc/.ply/.obj/.stl/.off file or a
        built-in synth:NAME (icosphere, torus, genus2, genus3, tentacles, capsule,
        rectangle, broken)
)"},
    {"analyze", R"(  analyze MESH [--outline] [--eigen K] [--adf T] [--reeb [--t T] [--refine N]] [--gltf-out FILE] [--float32] [--json]
        rotational symmetry axis, symmetry score and outline curve; the K smallest
        Laplace–Beltrami eigenvalues with timings; the Auto Diffusion Function at
        time T (statistics, and a GLB coloured by it); the Reeb graph of the ADF
        (nodes, edges, loops, critical points) and its joint/bone skeleton and
        segmentation (§5.5, refined N times at t/2, default 1; the GLB then shows
        the segments as colours and the bones as lines)
)"},
    {"analyze", R"(  analyze MESH --salient [--t-start T] [--json]
        the normalized ADF's Reeb graphs at t = T ×1.1 … 10 (T = 0.01: 73 scales),
        tracked across scales; the (1/2, 0.01)-salient regions with their best
        scale, total edge length and lifespan (chapter 6)
)"},
    {"outline", R"(  outline MESH... --svg FILE [--samples N]
  outline --manifest MANIFEST --svg FILE [--samples N]
        outline curves as an SVG drawing (each resampled to N points, default
        256): rows of ten meshes, or with a manifest a grid of its styles (rows)
        and functions (columns)
)"},
    {"train", R"(  train MANIFEST -o MODEL [--descriptors outline|3d|all|spectral] [--spectral] [--outline height|height+width] [--prior MODEL] [--threads N]
        every shape's outline curve and 3D descriptors, all dissimilarities and
        the consistency weights (TCF), stored as a model file; --outline height
        compares outlines at unit height only (the thesis), the default adds
        their CTIW at unit width (the pieces' proportions); --spectral adds
        ShapeDNA and the ADF signature to the 3D descriptors, --descriptors
        spectral uses those two alone (isometry-invariant: one body's poses);
        --prior MODEL: where the labels learn no function or style metric (one
        set plus one function known), that of a model trained on other sets
)"},
    {"train", R"(  train --library DB -o MODEL [--descriptors outline|3d|all|spectral] [--spectral]
        the same from a library's labelled shapes computed with those options
        (no feature is computed again)
)"},
    {"library", R"(  library add DB MANIFEST|JOURNAL... [--descriptors outline|3d|all|spectral] [--spectral] [--threads N] [--shard I/N]
        features of every input (a manifest's files, a journal's scans) on all
        cores into the SQLite library DB (created if missing), each stored as it
        is done; inputs stored already (same bytes, same options) are skipped, so
        a killed run resumes; an input that fails is reported and the rest go on
        (exit 1 if any failed); --shard I/N takes the I-th of N blocks of the
        inputs (0 <= I < N: one task of a job array)
  library merge DB SHARD_DB... [--json]
        adds the shapes of each SHARD_DB that DB does not hold, in order, in
        transactions (a cut-short merge resumes); shards of one add merged in
        order give the library one add over all inputs gives
  library learn DB [--descriptors outline|3d|all|spectral] [--spectral] [--outline height|height+width] [--max-pairs N] [--threads N] [--no-index] [--json]
        consistency weights (TCF) and σ's from the labelled shapes, kept in DB:
        every pair when at most N (default 100000), else a label-stratified
        sample of styles (what classify and replace --library use); then the
        signature index of the labelled shapes (256 bytes a shape, coarse lists),
        which add and merge keep current and the queries read (--no-index: none)
  library info DB [--json]
        shapes by style, function and feature options; the signature indexes
  library remove DB SOURCE...
        removes the shapes of a source (a file, or JOURNAL#SCAN_ID)
  library export DB MANIFEST
        a manifest of the library's files and labels
)"},
    {"classify", R"(  classify --model MODEL MESH... [--json]
        independent style and function labels with their likelihoods
  classify --library DB [--descriptors outline|3d|all|spectral] [--spectral] [--function F[,F...]]
          [--candidates N] [--probes N] [--exact] MESH... [--json]
        the same against a library's shapes (after library learn): the N
        (default 1024) shapes nearest in its signature index, among the lists
        probed, compared exactly; --exact: every shape, streamed; --function:
        only those functions' shapes are read (the query is one of them)
)"},
    {"sort", R"(  sort --model MODEL MANIFEST [--multistep] [--json]
        labels under the uniqueness constraint (assignment), optionally multi-step
  sort --library DB [--descriptors outline|3d|all|spectral] [--spectral] [--max-pairs N] MANIFEST ...
        the same against a library with its learned metric: through its signature
        index the library's sets nearest to the batch, as many as fit in N pairs
        (D_f between every shape, default 100000); without an index every labelled
        shape held as the model (at most N pairs)
)"},
    {"replace", R"(  replace --model MODEL --patient MANIFEST --missing FUNCTION
          [--strategy average|weighted|best] [--top N] [--json]
        the model's shapes of FUNCTION ranked as replacements for the patient
  replace --library DB [--descriptors outline|3d|all|spectral] [--spectral] --patient MANIFEST --missing FUNCTION
          [--candidates N] [--probes N] [--exact] ...
        the same from a library (after library learn): the styles of each
        patient shape's N (default 32) nearest shapes in the signature index,
        ranked exactly; --exact: every style with the patient's functions
)"},
    {"synth", R"(  synth shapes -o DIR [--seed N] [--draco]
        writes the built-in synthetic shapes as GLB files with a manifest.csv
)"},
    {"synth", R"(  synth chess -o DIR [--seed N] [--sets 9] [--multipart]
        chess sets (styles) × pawn, rook, bishop, queen, king (functions) as
        scanned surfaces of revolution (noise, holes, random pose), Draco GLB;
        --multipart: each pawn's ball a separate part, as CAD sets have it
)"},
    {"synth", R"(  synth teeth -o DIR [--seed N] [--mirror-copies]
        6 mouths × 2 sides × 10 tooth crowns, the second side alike but not a
        mirror copy (--mirror-copies: exact mirror images); mouth F repeats D
        with another tessellation
)"},
    {"experiment", R"(  experiment chess --data DIR [--descriptors outline|3d|all|spectral] [--outline height|height+width] [--weights training|all] [--prior MODEL] [--folds K | --report OUT] [--json]
        the sorting protocol of §7.5.1: every choice of one training style and
        one training function, single and multi-step assignment (Tables 7.3/7.4);
        consistency weights from each run's training labels (the default) or
        from every label, the unknowns' included (all: the thesis's §7.5.6);
        --folds K: leave sets out, the weights learned with every label of the
        other folds' sets and the protocol run on each fold's sets, and the
        function and style metrics learned there; --prior MODEL: the function
        and style metrics of a model trained on other sets (a lab's labelled
        library; refused when it learned on a set of DIR) read by every run
        whose own labels learn none; --report OUT: OUT/index.html
        with the outlines (sets × functions), the distance heatmap, the function
        confusion and mismatch tables and every scan's verdict; --outline as for
        train (height: the thesis's tables)
)"},
    {"experiment", R"(  experiment teeth --data DIR [--report OUT] [--json]
        consistency weights and TCF, TCF per training subset (Table 7.10), each
        style as a new patient sorted against the others (tooth types under the
        uniqueness constraint), and replacement queries for held-out mouths
        (§7.5.3); --report OUT: OUT/index.html with the heatmap, the weights, the
        new-patient confusion, the replacements and every scan's verdict
)"},
    {"replay", R"(  replay JOURNAL [--model MODEL | --library DB ...] [--json] [GROUP DECISIONS]
        processes a recorded session (the bridge's journal) offline: one result
        per scan (counts, timings, and the labels when a model is given), and the
        decisions of each group the session ended
)"},
    {"serve", R"(  serve --usb VID:PID [--model MODEL | --library DB ...] [--journal FILE] [--interface N]
        [--workers N] [--queue N] [--max-scans N] [--exit-after-unplugged-ms MS]
        [GROUP DECISIONS]
        the live session: scans from the scanner over USB are journaled, processed
        while the next arrives and answered; one JSON result line per scan on
        stdout (the same lines replay prints), and a group's decision lines when
        the scanner ends it; stops on SIGINT/SIGTERM; --library DB [--descriptors D]
        [--spectral] [--max-pairs N]: with its signature index each scan and each
        group against the library's styles nearest to it (multi-step within N
        pairs); without one the library held as the model, as sort holds it
)"},
    {"serve replay", R"(  GROUP DECISIONS (serve, replay; need --model): --sort [--multistep]
        each group's scans labelled under the uniqueness constraint (a group
        named by its scanner keeps that style: a set, a patient), and/or
        --replace FUNCTION[,FUNCTION...] [--strategy average|weighted|best] [--top N]
        donors from the model for the group's missing functions
)"},
    {"record", R"(  record --usb VID:PID -o FILE [--interface N] [--max-scans N]
        the same session without processing: FILE is a recording for replay
)"},
    {"serve record", R"(  serve|record --simulate MESH... | --playback CAPTURE | --link-fd N  [--capture FILE]
        the scanner simulated (sending MESH files), played back from a wire
        capture, or on the other end of a SOCK_SEQPACKET socket passed on file
        descriptor N, instead of USB; --capture writes every packet of the session.
        --simulate sends its meshes as one group, or groups of --group-size N
        (0: none), named --group-name NAME
)"},
    {"demo", R"(  demo [--report DIR] [--quick] [--threads N] [--quiet]
        the main job on built-in data: synthesizes chess sets and teeth, sends
        every scan (Draco GLB) through the Processor, sorts the chess pieces
        (outline curves and 3D descriptors, single and multi-step), learns the
        teeth's consistency weights, answers replacement queries, prints a
        summary and writes an HTML report (default ./turnstyle-report/)
)"},
};

constexpr std::string_view kFooter = R"(  --help, --version
  (train, classify, sort and replace also take --threads N and --quiet; a
  MANIFEST is a CSV 'path,style,function' with paths relative to it)

exit code 0 on success; otherwise non-zero with a one-line message on stderr
(serve, record and replay: 3 when they ran but a scan or a group decision failed,
1 when they could not).
)";

bool documents(const Usage& u, std::string_view command) {
  std::istringstream words{std::string(u.commands)};
  for (std::string w; words >> w;) {
    if (w == command) return true;
  }
  return false;
}

/// The usage of one command ("" for all): header, its entries, footer. Empty for a command
/// the help does not know.
std::string usage_text(std::string_view command) {
  std::string entries;
  for (const Usage& u : kUsages) {
    if (command.empty() || documents(u, command)) entries += u.text;
  }
  if (entries.empty()) return "";
  return std::string(kHeader) + entries + (command.empty() ? std::string(kFooter) : "\n" + std::string(kFooter.substr(kFooter.rfind("exit code"))));
}

bool asks_for_help(const std::vector<std::string>& args) {
  return std::any_of(args.begin(), args.end(), [](const std::string& a) { return a == "--help" || a == "-h"; });
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << usage_text("");
    return args.empty() ? 2 : 0;
  }
  if (asks_for_help(args)) {
    const std::string text = usage_text(args[0]);
    if (text.empty()) return turnstyle::cli::usage_error("unknown command '" + args[0] + "'");
    std::cout << text;
    return 0;
  }
  if (args[0] == "--version") {
    std::cout << "turnstyle " << turnstyle::version_string() << " (" << turnstyle::bridge::usb_backend_version() << ")\n";
    return 0;
  }
  const std::string command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  // Every command but info runs meshes back to back: keep their freed arrays for the next one.
  turnstyle::bridge::keep_freed_memory();
  try {
    if (command == "info") return turnstyle::cli::cmd_info(rest);
    if (command == "synth") return turnstyle::cli::cmd_synth(rest);
    if (command == "demo") return turnstyle::cli::cmd_demo(rest);
    if (command == "analyze") return turnstyle::cli::cmd_analyze(rest);
    if (command == "outline") return turnstyle::cli::cmd_outline(rest);
    if (command == "train") return turnstyle::cli::cmd_train(rest);
    if (command == "classify") return turnstyle::cli::cmd_classify(rest);
    if (command == "sort") return turnstyle::cli::cmd_sort(rest);
    if (command == "replace") return turnstyle::cli::cmd_replace(rest);
    if (command == "library") return turnstyle::cli::cmd_library(rest);
    if (command == "experiment") return turnstyle::cli::cmd_experiment(rest);
    if (command == "replay") return turnstyle::cli::cmd_replay(rest);
    if (command == "serve") return turnstyle::cli::cmd_serve(rest);
    if (command == "record") return turnstyle::cli::cmd_record(rest);
  } catch (const std::exception& e) {
    std::cerr << "turnstyle: internal error: " << e.what() << '\n';
    return 1;
  }
  return turnstyle::cli::usage_error("unknown command '" + command + "'");
}
