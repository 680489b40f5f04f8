// End to end through the `turnstyle` program: synth chess → train → classify / sort / replace,
// the JSON contracts of docs/results.md, and refusals of bad models and manifests.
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

#include "turnstyle/bridge/journal.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  int code = -1;
  std::string out;
};

/// Runs a shell command (its stderr discarded), capturing stdout and the exit code.
Run run_shell(const std::string& shell_command) {
  const std::string command = "{ " + shell_command + "; } 2>/dev/null";
  Run r;
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) r.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs the CLI with `args`.
Run run(const std::string& args) { return run_shell(std::string(TURNSTYLE_CLI_PATH) + " " + args); }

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

TEST_CASE("cli: a one-style model — classify says the style is the nearest neighbour's, a new set is sorted into its functions, a batch with no free label and an unanswerable replacement are refused") {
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

  Run refused = run("sort --model " + model + " " + (d / "no_style.csv").string() + " --quiet --json");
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
  CHECK(results[3].contains("error"));
  const std::string model = (d / "replay.model").string();
  REQUIRE(run("train " + (d / "manifest.csv").string() + " -o " + model + " --descriptors outline --quiet").code == 0);
  Run m = run("replay " + journal_path.string() + " --model " + model + " --json");
  REQUIRE(m.code == 3);
  const auto first = nlohmann::json::parse(m.out.substr(0, m.out.find('\n')));
  CHECK(first["function"] == "pawn");
  CHECK(first["style"] == "set01");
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
