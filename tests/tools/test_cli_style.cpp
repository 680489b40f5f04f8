// End to end through the `turnstyle` program: synth chess → train → classify / sort / replace,
// the JSON contracts of docs/json.md, and refusals of bad models and manifests.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support/run_cli.h"
#include "turnstyle/bridge/journal.h"

namespace fs = std::filesystem;
using namespace turnstyle;

namespace {

using test::Run;
using test::run;
using test::run_shell;

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

/// One temporary chess dataset (4 sets) shared by the cases below.
const fs::path& dataset() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("turnstyle_cli_style_" + std::to_string(::getpid()));
    fs::remove_all(d);
    const Run r = run("synth chess -o " + d.string() + " --sets 4 --seed 3");
    REQUIRE(r.code == 0);
    return d;
  }();
  return dir;
}

}  // namespace

TEST_CASE("cli: train, classify, sort and replace on a synthetic chess dataset") {
  const fs::path d = dataset();
  REQUIRE(fs::exists(d / "manifest.csv"));
  REQUIRE(fs::exists(d / "set01_pawn.glb"));
  // Training set: set02 whole and every pawn (the thesis's protocol); the rest are queries.
  std::string train = "path,style,function\n", queries = "path,style,function\n";
  std::map<std::string, std::pair<std::string, std::string>> truth;
  for (int s = 1; s <= 4; ++s) {
    for (const char* f : {"pawn", "rook", "bishop", "queen", "king"}) {
      const std::string set = "set0" + std::to_string(s), file = set + "_" + f + ".glb";
      truth[file] = {set, f};
      if (s == 2 || std::string(f) == "pawn") train += file + "," + set + "," + f + "\n";
      else queries += file + ",,\n";
    }
  }
  write_text(d / "train.csv", train);
  write_text(d / "queries.csv", queries);
  const std::string model = (d / "outline.model").string();
  Run t = run("train " + (d / "train.csv").string() + " -o " + model + " --descriptors outline --quiet --json");
  REQUIRE(t.code == 0);
  const auto tj = nlohmann::json::parse(t.out);
  CHECK(tj["shapes"] == 8);
  CHECK(tj["styles"].size() == 4);
  CHECK(tj["metrics"][0]["name"] == "outline_ctiw");

  Run s = run("sort --model " + model + " " + (d / "queries.csv").string() + " --quiet --json");
  REQUIRE(s.code == 0);
  const auto sj = nlohmann::json::parse(s.out);
  CHECK(sj["version"] == 1);
  REQUIRE(sj["assignments"].size() == 12);
  int function_right = 0;
  std::map<std::string, int> used;
  for (const auto& a : sj["assignments"]) {
    const auto& [style, function] = truth.at(a["path"].get<std::string>());
    function_right += a["function"] == function;
    CHECK(a.contains("cost"));
    ++used[a["style"].get<std::string>() + "/" + a["function"].get<std::string>()];
  }
  CHECK(used.size() == 12);  // distinct labels
  CHECK(function_right >= 10);
  Run m = run("sort --model " + model + " " + (d / "queries.csv").string() + " --quiet --json --multistep");
  REQUIRE(m.code == 0);
  CHECK(nlohmann::json::parse(m.out)["steps"].get<int>() >= 1);

  Run c = run("classify --model " + model + " " + (d / "set03_king.glb").string() + " --quiet --json");
  REQUIRE(c.code == 0);
  const auto cj = nlohmann::json::parse(c.out);
  REQUIRE(cj["results"].size() == 1);
  CHECK(cj["results"][0]["function"] == "king");
  CHECK(cj["results"][0]["function_likelihoods"].contains("king"));
}

TEST_CASE("cli: a one-style model — classify says the style is the nearest neighbour's, a new set is sorted into its functions named or not, a batch larger than one style and an unanswerable replacement are refused") {
  const fs::path d = dataset();
  std::string train = "path,style,function\n", new_set = "path,style,function\n", no_style = "path,style,function\n";
  const std::vector<std::string> functions = {"pawn", "rook", "bishop", "queen", "king"};
  for (const std::string& f : functions) {
    train += "set01_" + f + ".glb,set01," + f + "\n";
    new_set += "set03_" + f + ".glb,set03,\n";
    no_style += "set03_" + f + ".glb,,\n";
  }
  write_text(d / "one_style.csv", train);
  write_text(d / "new_set.csv", new_set);
  write_text(d / "no_style.csv", no_style);
  write_text(d / "two_sets.csv", no_style + "set02_pawn.glb,,\n");
  const std::string model = (d / "one_style.model").string();
  REQUIRE(run("train " + (d / "one_style.csv").string() + " -o " + model + " --descriptors outline --quiet").code == 0);

  Run c = run("classify --model " + model + " " + (d / "set03_king.glb").string() + " --quiet --json");
  REQUIRE(c.code == 0);
  const auto cj = nlohmann::json::parse(c.out)["results"][0];
  CHECK(cj["style"] == "set01");
  CHECK(cj["style_by"] == "nearest_neighbour");
  CHECK(cj["function_by"] == "likelihood");
  CHECK(cj["function"] == "king");

  Run s = run("sort --model " + model + " " + (d / "new_set.csv").string() + " --quiet --json");
  REQUIRE(s.code == 0);
  const auto sj = nlohmann::json::parse(s.out);
  REQUIRE(sj["assignments"].size() == functions.size());
  std::set<std::string> given;
  int right = 0;
  for (const auto& a : sj["assignments"]) {
    CHECK(a["style"] == "set03");
    CHECK(a["style_by"] == "given");
    CHECK(a["function_by"] == "likelihood");
    given.insert(a["function"].get<std::string>());
    right += a["path"].get<std::string>() == "set03_" + a["function"].get<std::string>() + ".glb";
  }
  CHECK(given.size() == functions.size());  // one of each function: the uniqueness constraint
  CHECK(right >= 4);

  // No style named and every label of the model carried: the batch is one new style ("new"),
  // each piece of a distinct function — the same assignment as when the set is named.
  Run unnamed = run("sort --model " + model + " " + (d / "no_style.csv").string() + " --quiet --json");
  REQUIRE(unnamed.code == 0);
  const auto uj = nlohmann::json::parse(unnamed.out);
  REQUIRE(uj["assignments"].size() == functions.size());
  for (std::size_t i = 0; i < functions.size(); ++i) {
    CHECK(uj["assignments"][i]["style"] == "new");
    CHECK(uj["assignments"][i]["function"] == sj["assignments"][i]["function"]);
  }
  // Six pieces cannot be one style of five functions: refused, nothing printed.
  Run refused = run("sort --model " + model + " " + (d / "two_sets.csv").string() + " --quiet --json");
  CHECK(refused.code == 2);
  CHECK(refused.out.empty());

  // A replacement query no style of the model can answer (its only king belongs to a style that
  // shares no function with the patient) is an error, not an empty list.
  write_text(d / "sparse.csv", "path,style,function\nset01_pawn.glb,set01,pawn\nset01_rook.glb,set01,rook\nset02_king.glb,set02,king\n");
  write_text(d / "patient_pawn.csv", "path,style,function\nset03_pawn.glb,,pawn\n");
  const std::string sparse = (d / "sparse.model").string();
  REQUIRE(run("train " + (d / "sparse.csv").string() + " -o " + sparse + " --descriptors outline --quiet").code == 0);
  Run none = run("replace --model " + sparse + " --patient " + (d / "patient_pawn.csv").string() + " --missing king --strategy average --json");
  CHECK(none.code == 1);
  CHECK(none.out.empty());
  Run some = run("replace --model " + model + " --patient " + (d / "patient_pawn.csv").string() + " --missing king --strategy average --json");
  REQUIRE(some.code == 0);
  CHECK(nlohmann::json::parse(some.out)["candidates"][0]["style"] == "set01");
}

TEST_CASE("cli: replace ranks the styles of a full library — bad models and manifests are refused") {
  const fs::path d = dataset();
  const std::string model = (d / "full.model").string();
  REQUIRE(run("train " + (d / "manifest.csv").string() + " -o " + model + " --descriptors outline --quiet").code == 0);
  // The patient: set04's pieces except the king, labelled by function only.
  write_text(d / "patient.csv", "path,style,function\nset04_pawn.glb,,pawn\nset04_rook.glb,,rook\nset04_bishop.glb,,bishop\nset04_queen.glb,,queen\n");
  for (const char* strategy : {"average", "weighted", "best"}) {
    Run r = run("replace --model " + model + " --patient " + (d / "patient.csv").string() + " --missing king --strategy " + strategy +
                " --top 3 --quiet --json");
    REQUIRE(r.code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["missing"] == "king");
    CHECK(j["strategy"] == strategy);
    REQUIRE(j["candidates"].size() == 3);
    // The patient's own set is in the library: its king is the top candidate.
    CHECK(j["candidates"][0]["style"] == "set04");
    CHECK(j["candidates"][0]["path"] == "set04_king.glb");
    CHECK(j["candidates"][0]["score"].get<double>() <= j["candidates"][1]["score"].get<double>());
  }
  CHECK(run("replace --model " + model + " --patient " + (d / "patient.csv").string() + " --missing knight").code != 0);
  // A corrupted model: one byte flipped.
  {
    std::fstream f(model, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    char byte = 0;
    f.read(&byte, 1);
    f.seekp(200);
    byte = static_cast<char>(byte ^ 0x40);
    f.write(&byte, 1);
  }
  CHECK(run("classify --model " + model + " " + (d / "set01_pawn.glb").string()).code != 0);
  write_text(d / "bad.csv", "file,label\nset01_pawn.glb,x\n");
  CHECK(run("train " + (d / "bad.csv").string() + " -o " + (d / "x.model").string()).code != 0);
  write_text(d / "missing.csv", "path,style,function\nnope.glb,a,b\nset01_pawn.glb,a,c\n");
  CHECK(run("train " + (d / "missing.csv").string() + " -o " + (d / "x.model").string() + " --quiet").code != 0);
  CHECK_FALSE(fs::exists(d / "x.model"));
  CHECK(run("train " + (d / "manifest.csv").string()).code == 2);  // no -o
}

TEST_CASE("cli: replay processes a recorded session, with and without a model, and reports a torn tail") {
  const fs::path d = dataset();
  const fs::path journal_path = d / "session.journal";
  fs::remove(journal_path);
  {
    auto journal = turnstyle::bridge::Journal::open(journal_path);
    REQUIRE(journal.ok());
    std::uint64_t id = 100;
    for (const char* file : {"set01_pawn.glb", "set02_rook.glb", "set03_king.glb"}) {
      std::ifstream in(d / file, std::ios::binary);
      const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      REQUIRE(journal->append(id++, turnstyle::bridge::PayloadFormat::kGlb, bytes).ok());
    }
    const std::vector<std::uint8_t> junk = {1, 2, 3};
    REQUIRE(journal->append(id++, turnstyle::bridge::PayloadFormat::kGlb, junk).ok());  // not a mesh
  }
  Run r = run("replay " + journal_path.string() + " --json");
  REQUIRE(r.code == 3);  // ran, but a scan failed
  std::istringstream lines(r.out);
  std::string line;
  std::vector<nlohmann::json> results;
  while (std::getline(lines, line)) results.push_back(nlohmann::json::parse(line));
  REQUIRE(results.size() == 4);
  CHECK(results[0]["scan_id"] == 100);
  CHECK(results[0]["vertices"].get<int>() > 1000);
  CHECK(results[0]["symmetry_score"].get<double>() > 0.9);
  // The verdict on each scan's features (docs/json.md): a scanned chess piece's outline and
  // descriptors are trusted; its notes say what preparing it did, if anything.
  CHECK(results[0]["verdict"]["outline"] == "trusted");
  CHECK(results[0]["verdict"]["descriptors"] == "trusted");
  CHECK(results[0]["verdict"]["notes"].is_array());
  CHECK_FALSE(results[3].contains("verdict"));
  CHECK(results[3].contains("error"));
  const std::string model = (d / "replay.model").string();
  REQUIRE(run("train " + (d / "manifest.csv").string() + " -o " + model + " --descriptors outline --quiet").code == 0);
  Run m = run("replay " + journal_path.string() + " --model " + model + " --json");
  REQUIRE(m.code == 3);
  const auto first = nlohmann::json::parse(m.out.substr(0, m.out.find('\n')));
  // Replay labels a scan as classify labels its file (§7.2.1 per scan: the style side reads the
  // model's learned style metric, and a piece of the model itself need not get its own style).
  const auto classified = nlohmann::json::parse(run("classify --model " + model + " " + (d / "set01_pawn.glb").string() + " --quiet --json").out);
  CHECK(first["function"] == "pawn");
  CHECK(first["style"] == classified["results"][0]["style"]);
  CHECK(first["function"] == classified["results"][0]["function"]);
  // A torn last record (the junk scan): the intact scans are still replayed, all of them meshes.
  fs::resize_file(journal_path, fs::file_size(journal_path) - 2);
  Run torn = run("replay " + journal_path.string() + " --json");
  REQUIRE(torn.code == 0);
  CHECK(std::count(torn.out.begin(), torn.out.end(), '\n') == 3);
  CHECK(run("replay /nonexistent.journal").code != 0);
}

TEST_CASE("cli: serve through the simulated scanner gives the results replay gives for its journal, and its wire capture played back") {
  const fs::path d = dataset();
  const std::string model = (d / "serve.model").string();
  REQUIRE(run("train " + (d / "manifest.csv").string() + " -o " + model + " --descriptors outline --quiet").code == 0);
  const fs::path journal = d / "live.journal";
  fs::remove(journal);
  const std::string files = (d / "set01_pawn.glb").string() + " " + (d / "set02_queen.glb").string() + " " + (d / "set03_king.glb").string();
  const fs::path capture = d / "live.tswr";
  Run live = run("serve --simulate " + files + " --model " + model + " --journal " + journal.string() + " --workers 2 --capture " +
                 capture.string());
  REQUIRE(live.code == 0);
  Run offline = run("replay " + journal.string() + " --model " + model + " --json");
  REQUIRE(offline.code == 0);
  auto lines = [](const std::string& text) {
    std::map<std::uint64_t, nlohmann::json> by_id;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      nlohmann::json j = nlohmann::json::parse(line);
      j.erase("timings_ms");  // the only field that may differ
      by_id[j["scan_id"].get<std::uint64_t>()] = j;
    }
    return by_id;
  };
  const auto a = lines(live.out), b = lines(offline.out);
  REQUIRE(a.size() == 3);
  CHECK(a == b);
  CHECK(a.at(1)["function"] == "pawn");
  CHECK(a.at(3)["function"] == "king");
  // The wire capture played back as the scanner gives the same results again.
  const fs::path again = d / "playback.journal";
  fs::remove(again);
  Run played = run("serve --playback " + capture.string() + " --model " + model + " --journal " + again.string());
  REQUIRE(played.code == 0);
  CHECK(lines(played.out) == a);
  // A recording of the same scans, without processing, replays to the same results too.
  const fs::path recording = d / "recorded.journal";
  fs::remove(recording);
  REQUIRE(run("record --simulate " + files + " -o " + recording.string()).code == 0);
  CHECK(lines(run("replay " + recording.string() + " --model " + model + " --json").out) == b);
}

namespace {

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::size_t count_lines(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

}  // namespace

TEST_CASE("cli: serve, record and replay refuse a file that is not theirs and leave it byte-identical") {
  const fs::path d = dataset();
  const fs::path foreign = d / "foreign.glb";
  fs::copy_file(d / "set02_rook.glb", foreign, fs::copy_options::overwrite_existing);
  const auto before = bytes_of(foreign);
  const std::string pawn = (d / "set01_pawn.glb").string();
  const fs::path fresh = d / "fresh.journal";
  fs::remove(fresh);
  const std::vector<std::string> commands = {
      "serve --simulate " + pawn + " --journal " + foreign.string(),
      "record --simulate " + pawn + " -o " + foreign.string(),
      "replay " + foreign.string(),
      "serve --playback " + foreign.string() + " --journal " + fresh.string(),
      "serve --simulate " + pawn + " --journal " + fresh.string() + " --capture " + foreign.string(),
  };
  for (const std::string& command : commands) {
    CAPTURE(command);
    Run r = run(command);
    CHECK(r.code == 1);
    CHECK(r.out.empty());
    CHECK(bytes_of(foreign) == before);
    // A wire capture to play back is read before the journal is created.
    if (command.rfind("serve --playback", 0) == 0) CHECK_FALSE(fs::exists(fresh));
  }
  // A journal of its own is appended to: a second session adds its scan after the first's.
  const fs::path journal = d / "twice.journal";
  fs::remove(journal);
  REQUIRE(run("record --simulate " + pawn + " -o " + journal.string()).code == 0);
  const auto first = bytes_of(journal);
  REQUIRE(run("record --simulate " + (d / "set02_queen.glb").string() + " -o " + journal.string()).code == 0);
  const auto both = bytes_of(journal);
  CHECK(std::equal(first.begin(), first.end(), both.begin()));
  CHECK(both.size() > first.size());
  // The simulated scanner's second session numbers its scan after the journal's last one.
  auto contents = turnstyle::bridge::read_journal(journal);
  REQUIRE(contents.ok());
  REQUIRE(contents->records.size() == 2);
  CHECK(contents->records[0].scan_id == 1);
  CHECK(contents->records[1].scan_id == 2);
  CHECK(contents->header.creator.find(" record") != std::string::npos);
}

TEST_CASE("cli: serve exits 3 when a scan fails to decode, and a full disk stops it with exit 1 after the stored scans' results") {
  const fs::path d = dataset();
  const fs::path junk = d / "junk.bin";
  write_text(junk, "not a mesh at all");
  const fs::path journal = d / "exit.journal";
  fs::remove(journal);
  Run r = run("serve --simulate " + junk.string() + " --journal " + journal.string());
  CHECK(r.code == 3);
  CHECK(count_lines(r.out) == 1);
  CHECK(r.out.find("\"error\"") != std::string::npos);
  // Disk full: a file-size limit (ulimit -f, 512-byte blocks) that lets the journal take the
  // pawn but not the queen. The pawn's result is printed, the queen is not acknowledged, the
  // exit code is 1, and the journal replays to the pawn alone.
  const fs::path pawn = d / "set01_pawn.glb", queen = d / "set02_queen.glb", king = d / "set03_king.glb";
  REQUIRE(fs::file_size(queen) > 4096);
  const std::uintmax_t limit_blocks = (fs::file_size(pawn) + 1024 + fs::file_size(queen) / 2) / 512;
  const fs::path full = d / "full.journal";
  fs::remove(full);
  Run stopped = run_shell("ulimit -f " + std::to_string(limit_blocks) + "; " + std::string(TURNSTYLE_CLI_PATH) + " serve --simulate " +
                          pawn.string() + " " + queen.string() + " " + king.string() + " --journal " + full.string());
  CHECK(stopped.code == 1);
  CHECK(count_lines(stopped.out) == 1);
  CHECK(stopped.out.find("\"scan_id\":1,") != std::string::npos);
  Run replayed = run("replay " + full.string() + " --json");
  CHECK(replayed.code == 0);
  CHECK(count_lines(replayed.out) == 1);
  auto contents = turnstyle::bridge::read_journal(full);
  REQUIRE(contents.ok());
  CHECK(contents->problems.empty());
  CHECK(contents->records.size() == 1);
}

namespace {

/// The lines of a JSON-lines output of the given "type" ("scan", "group_sort", "group_replace").
std::vector<nlohmann::json> lines_of_type(const std::string& text, const std::string& type) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    nlohmann::json j = nlohmann::json::parse(line);
    if (j.value("type", "") == type) out.push_back(std::move(j));
  }
  return out;
}

/// "set04_rook.glb" → "rook"; "A_6M.glb" → "6M".
std::string function_in_name(const std::string& path) {
  const std::string file = fs::path(path).stem().string();
  return file.substr(file.find('_') + 1);
}

/// A model of sets 1–3 of the dataset (outline), trained once: set 4 is new to it.
std::string library_model(const fs::path& d) {
  const fs::path model = d / "library.model";
  if (fs::exists(model)) return model.string();
  std::string library = "path,style,function\n";
  for (int s = 1; s <= 3; ++s) {
    for (const char* f : {"pawn", "rook", "bishop", "queen", "king"}) library += "set0" + std::to_string(s) + "_" + f + ".glb,set0" + std::to_string(s) + "," + f + "\n";
  }
  write_text(d / "library.csv", library);
  REQUIRE(run("train " + (d / "library.csv").string() + " -o " + model.string() + " --descriptors outline --quiet").code == 0);
  return model.string();
}

/// An array of per-scan entries without their source names (replay does not know them).
nlohmann::json without_sources_of(nlohmann::json entries) {
  for (auto& e : entries) e.erase("source");
  return entries;
}

/// A group decision's assignments without the source names (replay does not know them).
nlohmann::json without_sources(nlohmann::json decision) {
  decision["assignments"] = without_sources_of(decision["assignments"]);
  return decision;
}

}  // namespace

TEST_CASE("cli: serve --sort places every piece of a chess set sent out of order, and replay --sort of its journal gives the same decision") {
  const fs::path d = dataset();
  // A library of sets 1–3; set 4 comes on the turntable as one group, named.
  const std::string model = library_model(d);
  std::string files;
  for (const char* f : {"queen", "pawn", "king", "bishop", "rook"}) files += (d / ("set04_" + std::string(f) + ".glb")).string() + " ";
  const fs::path journal = d / "set04.journal";
  fs::remove(journal);
  Run live = run("serve --simulate " + files + "--model " + model + " --journal " + journal.string() + " --sort --group-name set04 --workers 2");
  REQUIRE(live.code == 0);
  const auto scans = lines_of_type(live.out, "scan");
  REQUIRE(scans.size() == 5);
  for (const auto& s : scans) {
    CHECK(s["version"] == 2);
    CHECK(s["group"] == 1);
    CHECK(s["evidence"]["function"].size() == 3);
    CHECK(s["evidence"]["nearest"]["path"].get<std::string>().find(".glb") != std::string::npos);
    // Three sets × five functions: both sides' metrics are learned, and each scan says so.
    CHECK(s["evidence"]["reads"]["function"] == "function metric");
    CHECK(s["evidence"]["reads"]["style"] == "style metric");
  }
  const auto sorted = lines_of_type(live.out, "group_sort");
  REQUIRE(sorted.size() == 1);
  const nlohmann::json& g = sorted[0];
  CHECK(live.out.rfind("\"group_sort\"") > live.out.rfind("\"type\":\"scan\""));  // after the group's scan lines
  CHECK((g["declared_scans"] == 5 && g["scans"] == 5 && g["unreceived"] == 0 && g["name"] == "set04"));
  REQUIRE(g["assignments"].size() == 5);
  std::set<std::string> functions;
  for (const auto& a : g["assignments"]) {
    CHECK(a["style"] == "set04");
    CHECK(a["style_by"] == "given");
    CHECK(a["function"] == function_in_name(a["source"]));  // each piece placed right
    CHECK(a["trusted"] == true);  // each scan's verdict, with the decision
    functions.insert(a["function"].get<std::string>());
  }
  CHECK(functions.size() == 5);
  Run offline = run("replay " + journal.string() + " --model " + model + " --sort --json");
  REQUIRE(offline.code == 0);
  const auto replayed = lines_of_type(offline.out, "group_sort");
  REQUIRE(replayed.size() == 1);
  CHECK(replayed[0] == without_sources(g));
  // The thesis's batch: trained on set02 and every pawn, the other 12 pieces as one group of
  // unknown styles, out of order; single- and multi-step place all of them.
  std::string train = "path,style,function\n";
  std::string queries;
  for (int s = 1; s <= 4; ++s) {
    for (const char* f : {"pawn", "rook", "bishop", "queen", "king"}) {
      const std::string set = "set0" + std::to_string(s), file = set + "_" + f + ".glb";
      if (s == 2 || std::string(f) == "pawn") train += file + "," + set + "," + f + "\n";
      else queries = (d / file).string() + " " + queries;
    }
  }
  write_text(d / "batch_train.csv", train);
  const std::string batch_model = (d / "batch.model").string();
  REQUIRE(run("train " + (d / "batch_train.csv").string() + " -o " + batch_model + " --descriptors outline --quiet").code == 0);
  const fs::path batch = d / "batch.journal";
  fs::remove(batch);
  Run mixed = run("serve --simulate " + queries + "--model " + batch_model + " --journal " + batch.string() + " --sort");
  REQUIRE(mixed.code == 0);
  for (const char* step : {"", " --multistep"}) {
    CAPTURE(step);
    const bool multistep = !std::string(step).empty();
    // Single-step: the live decision; multi-step: the journal replayed.
    const Run r = multistep ? run("replay " + batch.string() + " --model " + batch_model + " --sort --json" + step) : mixed;
    REQUIRE(r.code == 0);
    const auto decision = lines_of_type(r.out, "group_sort");
    REQUIRE(decision.size() == 1);
    REQUIRE(decision[0]["assignments"].size() == 12);
    CHECK(decision[0]["multistep"] == multistep);
    std::set<std::string> labels;
    for (const auto& a : decision[0]["assignments"]) labels.insert(a["style"].get<std::string>() + "/" + a["function"].get<std::string>());
    CHECK(labels.size() == 12);
    int right = 0;
    for (const auto& a : decision[0]["assignments"]) {
      // The simulated scanner numbered the files in the order given (queries, reversed build).
      std::istringstream words(queries);
      std::string file;
      for (std::uint64_t i = 0; i < a["scan_id"].get<std::uint64_t>(); ++i) words >> file;
      right += fs::path(file).stem().string() == a["style"].get<std::string>() + "_" + a["function"].get<std::string>();
    }
    CHECK(right == 12);
  }
}

TEST_CASE("cli: serve --replace ranks donors for a patient whose crowns are not in the library, the mirror side first, under every strategy, replay as live") {
  const fs::path d = fs::temp_directory_path() / ("turnstyle_cli_teeth_" + std::to_string(::getpid()));
  fs::remove_all(d);
  // Mirror copies: the sides of one mouth are then each other's best donors under every
  // strategy, which is what this case checks the serve / replay mechanics with (with the sides
  // merely alike the "best" strategy finds the mirror first for 75 of 120, docs/results.md).
  REQUIRE(run("synth teeth -o " + d.string() + " --seed 3 --mirror-copies").code == 0);
  // The library: mouth B (both sides) and a (A's mirror side) — never A itself. The patient:
  // A's eight other crowns (6M and 1I missing).
  std::string library = "path,style,function\n";
  std::ifstream manifest(d / "manifest.csv");
  std::string row;
  std::getline(manifest, row);
  std::string patient;
  while (std::getline(manifest, row)) {
    const std::string style = row.substr(row.find(',') + 1, row.rfind(',') - row.find(',') - 1);
    if (style == "a" || style == "B" || style == "b") library += row + "\n";
    const std::string file = row.substr(0, row.find(','));
    if (style == "A" && file != "A_6M.glb" && file != "A_1I.glb") patient += (d / file).string() + " ";
  }
  write_text(d / "library.csv", library);
  const std::string model = (d / "library.model").string();
  REQUIRE(run("train " + (d / "library.csv").string() + " -o " + model + " --descriptors outline --quiet").code == 0);
  // Live with the weighted strategy; its journal replayed with the two others.
  const fs::path journal = d / "patient.journal";
  Run live = run("serve --simulate " + patient + "--model " + model + " --journal " + journal.string() +
                 " --replace 6M,1I --top 3 --group-name A --strategy weighted");
  REQUIRE(live.code == 0);
  const auto live_lines = lines_of_type(live.out, "group_replace");
  REQUIRE(live_lines.size() == 2);
  for (const auto& f : live_lines[0]["functions"]) CHECK(f["function"] == function_in_name(f["source"]));
  for (const char* strategy : {"weighted", "average", "best"}) {
    CAPTURE(strategy);
    std::vector<nlohmann::json> replace = live_lines;
    if (std::string(strategy) != "weighted") {
      Run r = run("replay " + journal.string() + " --model " + model + " --json --replace 6M,1I --top 3 --strategy " + strategy);
      REQUIRE(r.code == 0);
      replace = lines_of_type(r.out, "group_replace");
      REQUIRE(replace.size() == 2);
      for (std::size_t k = 0; k < 2; ++k) CHECK(without_sources_of(replace[k]["functions"]) == without_sources_of(live_lines[k]["functions"]));
    }
    CHECK(replace[0]["missing"] == "6M");
    CHECK(replace[1]["missing"] == "1I");
    for (const auto& line : replace) {
      CHECK(line["strategy"] == strategy);
      REQUIRE(line["candidates"].size() == 3);
      CHECK(line["candidates"][0]["style"] == "a");  // the patient's own other side
      CHECK(line["candidates"][0]["path"] == "a_" + line["missing"].get<std::string>() + ".glb");
      CHECK(line["candidates"][0]["rank"] == 1);
      CHECK(line["candidates"][0]["distance"].get<double>() <= line["candidates"][1]["distance"].get<double>());
      // The patient's crowns got their types from the group sort, the missing ones excluded.
      REQUIRE(line["functions"].size() == 8);
    }
  }
  fs::remove_all(d);
}

TEST_CASE("cli: group decisions refuse what cannot be decided — no model, an unknown missing type — and list a scan that failed to decode") {
  const fs::path d = dataset();
  const std::string pawn = (d / "set04_pawn.glb").string(), rook = (d / "set04_rook.glb").string();
  CHECK(run("serve --simulate " + pawn + " --sort --journal " + (d / "nomodel.journal").string()).code == 2);
  CHECK_FALSE(fs::exists(d / "nomodel.journal"));
  const std::string model = library_model(d);
  Run unknown = run_shell(std::string(TURNSTYLE_CLI_PATH) + " serve --simulate " + pawn + " --model " + model + " --replace dragon 2>&1");
  CHECK(unknown.code == 2);
  CHECK(unknown.out.find("'dragon' is not one of the model's functions (pawn, rook, bishop, queen, king)") != std::string::npos);
  CHECK(run("serve --usb 1209:0005 --group-size 2").code == 2);  // groups of a real scanner are its own
  // A group with an undecodable scan: exit 3, the decision lists it and places the others.
  const fs::path junk = d / "junk_in_group.bin";
  write_text(junk, "not a mesh at all");
  const fs::path journal = d / "junk_group.journal";
  fs::remove(journal);
  Run r = run("serve --simulate " + pawn + " " + junk.string() + " " + rook + " --model " + model + " --journal " + journal.string() +
              " --sort --group-name set04");
  CHECK(r.code == 3);
  const auto decision = lines_of_type(r.out, "group_sort");
  REQUIRE(decision.size() == 1);
  CHECK(decision[0]["scans"] == 2);
  CHECK(decision[0]["declared_scans"] == 3);
  REQUIRE(decision[0]["failed"].size() == 1);
  CHECK(decision[0]["failed"][0]["scan_id"] == 2);
  REQUIRE(decision[0]["assignments"].size() == 2);
  CHECK(decision[0]["assignments"][0]["function"] == "pawn");
  CHECK(decision[0]["assignments"][1]["function"] == "rook");
  CHECK(run("replay " + journal.string() + " --model " + model + " --multistep").code == 2);  // --multistep without --sort
  // More scans than the group's free functions: the decision says so, exit 3, never a partial answer.
  std::string six;
  for (const char* f : {"pawn", "rook", "bishop", "queen", "king", "pawn"}) six += (d / ("set04_" + std::string(f) + ".glb")).string() + " ";
  const fs::path crowded = d / "crowded.journal";
  fs::remove(crowded);
  Run over = run("serve --simulate " + six + "--model " + model + " --journal " + crowded.string() + " --sort --group-name set04");
  CHECK(over.code == 3);
  const auto refused = lines_of_type(over.out, "group_sort");
  REQUIRE(refused.size() == 1);
  CHECK(refused[0]["error"].get<std::string>().find("cannot get a label") != std::string::npos);
  CHECK_FALSE(refused[0].contains("assignments"));
}
