// `turnstyle library` end to end (issue 21): add from manifests and journals, skip what is
// stored, resume after a kill, report a failing input and go on, info / remove / export, and
// `train --library` giving the model `train MANIFEST` gives, `library learn` and classify /
// replace --library giving what --model gives.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support/run_cli.h"
#include "turnstyle.h"
#include "turnstyle/io/model_file.h"
#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/shape/feature_blob.h"

namespace fs = std::filesystem;
using namespace turnstyle;

namespace {

using test::Run;
using test::run;
using test::run_shell;

const std::string kCli = TURNSTYLE_CLI_PATH;

nlohmann::json json_of(const Run& r) {
  INFO(r.out);
  REQUIRE(!r.out.empty());
  return nlohmann::json::parse(r.out);
}

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// A fresh folder with `sets` synthetic chess sets (5 Draco GLB pieces each, manifest.csv).
/// The cases use outline features only: the 3D descriptors cost minutes under the sanitizers,
/// and what the library does with a shape does not depend on which features it has.
fs::path chess_folder(const std::string& name, int sets) {
  const fs::path d = fs::temp_directory_path() / ("turnstyle_cli_library_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  REQUIRE(run("synth chess -o " + d.string() + " --sets " + std::to_string(sets) + " --seed 5").code == 0);
  return d;
}

/// Every shape of a library file as (id, source, sha256, labels, options, feature blob), in id order.
std::vector<std::string> library_rows(const std::string& db) {
  auto store = io::SqliteLibrary::open(db, io::LibraryAccess::kReadOnly);
  REQUIRE_MESSAGE(store.ok(), store.status().to_string());
  std::vector<std::string> rows;
  REQUIRE((*store)->scan({}, [&](LibraryShape&& s) {
    const std::vector<std::uint8_t> blob = serialize_features(s.features, s.options);
    rows.push_back(std::to_string(s.id) + "|" + s.source + "|" + s.sha256 + "|" + s.style + "|" + s.function + "|" + s.options_key + "|" +
                   std::string(blob.begin(), blob.end()));
    return Status();
  }).ok());
  return rows;
}

}  // namespace

TEST_CASE("library: add skips what is stored, and train --library gives train MANIFEST's model") {
  const fs::path d = chess_folder("train", 3);
  const std::string db = (d / "lib.db").string(), manifest = (d / "manifest.csv").string();
  const nlohmann::json first = json_of(run("library add " + db + " " + manifest + " --descriptors outline --threads 2 --quiet --json"));
  CHECK(first["added"] == 15);
  CHECK(first["skipped"] == 0);
  CHECK(first["failed"].empty());
  const nlohmann::json again = json_of(run("library add " + db + " " + manifest + " --descriptors outline --quiet --json"));
  CHECK(again["added"] == 0);
  CHECK(again["skipped"] == 15);
  const nlohmann::json info = json_of(run("library info " + db + " --json"));
  CHECK(info["shapes"] == 15);
  CHECK(info["styles"]["set02"] == 5);
  CHECK(info["functions"]["queen"] == 3);
  REQUIRE(info["options"].size() == 1);
  CHECK(info["options"].begin().key().find("outline=1 descriptors=0") == 0);
  // The model from the library equals the model from the manifest (paths aside: the library
  // records absolute ones).
  const std::string from_library = (d / "library.model").string(), from_manifest = (d / "manifest.model").string();
  REQUIRE(run("train --library " + db + " -o " + from_library + " --descriptors outline --quiet").code == 0);
  REQUIRE(run("train " + manifest + " -o " + from_manifest + " --descriptors outline --quiet").code == 0);
  auto a = turnstyle::io::read_model_file(from_library);
  auto b = turnstyle::io::read_model_file(from_manifest);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->labels == b->labels);
  CHECK(a->style_names == b->style_names);
  CHECK(a->combined == b->combined);
  CHECK(a->weights.weight == b->weights.weight);
  CHECK(fs::path(a->paths[3]).filename() == fs::path(b->paths[3]).filename());
  CHECK(fs::path(a->paths[3]).is_absolute());
  // library learn: every pair of 15 shapes, the model file's weights; classify and replace
  // --library give what --model gives (the nearest shape's id aside).
  const nlohmann::json learned = json_of(run("library learn " + db + " --descriptors outline --json"));
  CHECK(learned["sampled"] == false);
  CHECK(learned["pairs"] == 105);
  CHECK(learned["metrics"][0]["weight"] == b->weights.weight(0));
  const std::string queries = (d / "set01_rook.glb").string() + " " + (d / "set03_queen.glb").string();
  nlohmann::json by_model = json_of(run("classify --model " + from_manifest + " " + queries + " --quiet --json"));
  nlohmann::json by_library = json_of(run("classify --library " + db + " --descriptors outline " + queries + " --quiet --json"));
  for (nlohmann::json& r : by_library["results"]) {
    CHECK(r["nearest"]["id"] > 0);
    r.erase("nearest");
    // Through the signature index `library learn` built: 15 shapes in 4 lists, every list read,
    // so every shape compared, as --model does.
    CHECK(r["search"]["indexed"] == true);
    CHECK(r["search"]["candidates"] == 15);
    r.erase("search");
  }
  CHECK(learned["index"]["entries"] == 15);
  CHECK(by_model == by_library);
  const nlohmann::json indexes = json_of(run("library info " + db + " --json"))["indexes"];
  REQUIRE(indexes.size() == 1);
  CHECK(indexes[0]["entries"] == 15);
  CHECK(indexes[0]["stale"] == false);
  const nlohmann::json exact = json_of(run("classify --library " + db + " --descriptors outline --exact " + queries + " --quiet --json"));
  CHECK(exact["results"][0]["search"]["indexed"] == false);
  CHECK(exact["results"][0]["search"]["note"] == "exact scan asked for");
  CHECK(exact["results"][0]["style"] == by_model["results"][0]["style"]);
  CHECK(run_shell(kCli + " classify --library " + db + " --descriptors outline --candidates 0 " + queries + " --quiet 2>/dev/null").code == 2);
  CHECK(run_shell(kCli + " classify --model " + from_manifest + " --exact " + queries + " --quiet 2>/dev/null").code == 2);
  std::ofstream(d / "patient.csv") << "path,style,function\nset03_pawn.glb,,pawn\nset03_rook.glb,,rook\nset03_bishop.glb,,bishop\n";
  const std::string patient = " --patient " + (d / "patient.csv").string() + " --missing king --quiet --json";
  nlohmann::json donors_model = json_of(run("replace --model " + from_manifest + patient));
  nlohmann::json donors_library = json_of(run("replace --library " + db + " --descriptors outline" + patient));
  REQUIRE(donors_model["candidates"].size() == 3);
  REQUIRE(donors_library["candidates"].size() == 3);
  CHECK(donors_library["search"]["indexed"] == true);
  CHECK(json_of(run("replace --library " + db + " --descriptors outline --exact" + patient))["candidates"] == donors_library["candidates"]);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(donors_library["candidates"][i]["style"] == donors_model["candidates"][i]["style"]);
    CHECK(donors_library["candidates"][i]["score"] == donors_model["candidates"][i]["score"]);
    CHECK(fs::path(donors_library["candidates"][i]["path"].get<std::string>()).filename() ==
          fs::path(donors_model["candidates"][i]["path"].get<std::string>()).filename());
  }
  // sort, serve and replay --library: through the index, with every set near enough, the model file's answers.
  std::ofstream(d / "sort.csv") << "path,style,function\nset02_pawn.glb,newset,\nset02_rook.glb,,\nset02_king.glb,,\n";
  const std::string sort_manifest = (d / "sort.csv").string();
  const nlohmann::json sorted_model = json_of(run("sort --model " + from_manifest + " " + sort_manifest + " --multistep --quiet --json"));
  CHECK(sorted_model["assignments"][1]["style"] == "newset");
  CHECK(json_of(run("sort --library " + db + " --descriptors outline " + sort_manifest + " --multistep --quiet --json")) == sorted_model);
  // Through the index the batch sorts against the styles nearest to it that fit in the bound (2
  // sets of 5 are 45 pairs); a library without an index is held whole, and 15 shapes are 105 pairs.
  const nlohmann::json nearest_two = json_of(run("sort --library " + db + " --descriptors outline --max-pairs 100 " + sort_manifest + " --quiet --json"));
  CHECK(nearest_two["assignments"].size() == 3);
  CHECK(nearest_two["assignments"][0]["style"] == "newset");
  const std::string unindexed = (d / "unindexed.db").string();
  REQUIRE(run("library merge " + unindexed + " " + db + " --json").code == 0);
  REQUIRE(run("library learn " + unindexed + " --descriptors outline --no-index --json").code == 0);
  const Run too_many = run_shell(kCli + " sort --library " + unindexed + " --descriptors outline --max-pairs 100 " + sort_manifest + " --quiet 2>&1");
  CHECK(too_many.code == 1);
  CHECK(too_many.out.find("limit_exceeded") != std::string::npos);
  auto scan_lines = [&](const std::string& target, const std::string& journal) {
    const Run served = run("serve --simulate " + queries + " " + target + " --journal " + (d / journal).string());
    REQUIRE(served.code == 0);
    std::vector<nlohmann::json> scans;
    std::istringstream lines(served.out);
    for (std::string line; std::getline(lines, line);) {
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j["type"] == "scan") scans.push_back({j["style"], j["function"], j["evidence"]["style"], j["evidence"]["function"]});
    }
    return scans;
  };
  const auto served_model = scan_lines("--model " + from_manifest, "model.journal");
  REQUIRE(served_model.size() == 2);
  CHECK(scan_lines("--library " + db + " --descriptors outline", "library.journal") == served_model);
  // The C API holds the library as serve does: a replay of the recording gives the labels a
  // model file gives; a bound too small and unlearned options are error codes with messages.
  auto replayed = [&](turnstyle_model* m) {
    turnstyle_session_options options;
    turnstyle_session_options_default(&options);
    options.model = m;
    turnstyle_session* session = nullptr;
    char error[256];
    REQUIRE_MESSAGE(turnstyle_session_open_recording((d / "model.journal").c_str(), &options, &session, error, sizeof error) == TURNSTYLE_OK, error);
    std::vector<std::string> labels;
    std::vector<char> buffer(1 << 20);
    while (!turnstyle_session_done(session)) {
      REQUIRE(turnstyle_session_poll(session, 100) == TURNSTYLE_OK);
      std::uint64_t id = 0;
      std::size_t length = 0;
      while (turnstyle_session_next_result(session, &id, buffer.data(), buffer.size(), &length) == TURNSTYLE_OK) {
        const nlohmann::json j = nlohmann::json::parse(std::string(buffer.data(), length));
        labels.push_back(j.value("style", std::string()) + "/" + j.value("function", std::string()));
      }
    }
    turnstyle_session_close(session);
    return labels;
  };
  char error[256];
  turnstyle_model* file_model = nullptr;
  turnstyle_model* library_model = nullptr;
  REQUIRE_MESSAGE(turnstyle_model_load(from_manifest.c_str(), &file_model, error, sizeof error) == TURNSTYLE_OK, error);
  REQUIRE_MESSAGE(turnstyle_model_load_library(db.c_str(), "outline", 0, 0, &library_model, error, sizeof error) == TURNSTYLE_OK, error);
  const std::vector<std::string> by_file = replayed(file_model);
  CHECK(by_file.size() == 2);
  CHECK(by_file.front() == "set01/rook");
  CHECK(replayed(library_model) == by_file);
  turnstyle_model_free(file_model);
  turnstyle_model_free(library_model);
  // With its signature index a library is not held whole: the pair bound is the multi-step
  // models' (test_library_neighbourhood). Without an index it is held, within the bound.
  turnstyle_model* refused = nullptr;
  REQUIRE_MESSAGE(turnstyle_model_load_library(db.c_str(), "outline", 0, 100, &refused, error, sizeof error) == TURNSTYLE_OK, error);
  turnstyle_model_free(refused);
  refused = nullptr;
  CHECK(turnstyle_model_load_library(unindexed.c_str(), "outline", 0, 100, &refused, error, sizeof error) == TURNSTYLE_E_LIMIT_EXCEEDED);
  CHECK(refused == nullptr);
  CHECK(std::string(error).find("105 pairs") != std::string::npos);
  CHECK(turnstyle_model_load_library(db.c_str(), "3d", 0, 0, &refused, error, sizeof error) == TURNSTYLE_E_NOT_FOUND);
  CHECK(turnstyle_model_load_library(db.c_str(), "curvy", 0, 0, &refused, error, sizeof error) == TURNSTYLE_E_INVALID_ARGUMENT);
  // Nothing learned for other options: a clear error naming the command that learns.
  const Run unlearned = run_shell(kCli + " classify --library " + db + " --descriptors 3d " + queries + " --quiet 2>&1");
  CHECK(unlearned.code == 1);
  CHECK(unlearned.out.find("run turnstyle library learn") != std::string::npos);
  // A library without shapes of the asked options cannot train.
  CHECK(run("train --library " + db + " -o " + from_library + " --descriptors all --quiet").code != 0);
  // Export: a manifest of the files, in order, that trains the same model again.
  const fs::path exported = d / "exported.csv";
  REQUIRE(run("library export " + db + " " + exported.string()).code == 0);
  const std::string text = file_text(exported);
  CHECK(text.rfind("path,style,function\n", 0) == 0);
  CHECK(std::count(text.begin(), text.end(), '\n') == 16);
  fs::remove_all(d);
}

TEST_CASE("library: a failing input is reported and the rest stored, a killed run resumes, remove and foreign files") {
  const fs::path d = chess_folder("faults", 2);
  const std::string db = (d / "lib.db").string();
  // One piece truncated: refused with its name, the other 14 stored, exit 1.
  const std::string broken = file_text(d / "set02_rook.glb");
  std::ofstream(d / "set02_rook.glb", std::ios::binary | std::ios::trunc) << broken.substr(0, broken.size() / 3);
  Run partial = run("library add " + db + " " + (d / "manifest.csv").string() + " --descriptors outline --threads 2 --quiet --json");
  CHECK(partial.code == 1);
  const nlohmann::json p = json_of(partial);
  CHECK(p["added"] == 9);
  REQUIRE(p["failed"].size() == 1);
  CHECK(p["failed"][0]["source"].get<std::string>().find("set02_rook.glb") != std::string::npos);
  // Repaired, the next run adds only it.
  std::ofstream(d / "set02_rook.glb", std::ios::binary | std::ios::trunc) << broken;
  const nlohmann::json fixed = json_of(run("library add " + db + " " + (d / "manifest.csv").string() + " --descriptors outline --quiet --json"));
  CHECK(fixed["added"] == 1);
  CHECK(fixed["skipped"] == 9);
  // Killed (SIGKILL) while adding to a second library: what was stored stays, the rerun adds
  // the rest, and the file is intact.
  const std::string db2 = (d / "killed.db").string();
  // The kill comes as soon as `library info` (reading beside the writer) sees a stored shape.
  run_shell("( " + kCli + " library add " + db2 + " " + (d / "manifest.csv").string() + " --descriptors outline --threads 2 --quiet & pid=$!; " +
            "for i in $(seq 400); do " + kCli + " library info " + db2 + " --json 2>/dev/null | grep -q '\"shapes\": *[1-9]' && break; " +
            "sleep 0.02; done; kill -9 $pid; wait $pid ) >/dev/null");
  const nlohmann::json resumed =
      json_of(run("library add " + db2 + " " + (d / "manifest.csv").string() + " --descriptors outline --threads 2 --quiet --json"));
  MESSAGE("stored before the kill: ", resumed["skipped"]);
  CHECK(resumed["skipped"].get<int>() >= 1);
  CHECK(resumed["added"].get<int>() + resumed["skipped"].get<int>() == 10);
  CHECK(json_of(run("library info " + db2 + " --json"))["shapes"] == 10);
  // Remove by file (resolved to the source stored) and by an unknown source.
  CHECK(run("library remove " + db + " " + (d / "set01_king.glb").string()).code == 0);
  CHECK(json_of(run("library info " + db + " --json"))["shapes"] == 9);
  CHECK(run("library remove " + db + " /nowhere/x.glb").code == 1);
  // A file that is not a library is refused and left as it was.
  const std::string manifest_text = file_text(d / "manifest.csv");
  CHECK(run("library add " + (d / "manifest.csv").string() + " " + (d / "manifest.csv").string()).code != 0);
  CHECK(run("library info " + (d / "manifest.csv").string()).code != 0);
  CHECK(file_text(d / "manifest.csv") == manifest_text);
  CHECK(run("library info " + (d / "missing.db").string()).code != 0);
  CHECK_FALSE(fs::exists(d / "missing.db"));
  fs::remove_all(d);
}

TEST_CASE("library: scans of a recorded session are added with their journal and scan id") {
  const fs::path d = chess_folder("journal", 2);
  const fs::path journal = d / "session.journal";
  REQUIRE(run("serve --simulate " + (d / "set01_pawn.glb").string() + " " + (d / "set01_queen.glb").string() + " --journal " + journal.string()).code == 0);
  const std::string db = (d / "lib.db").string();
  const nlohmann::json added = json_of(run("library add " + db + " " + journal.string() + " --descriptors outline --quiet --json"));
  CHECK(added["added"] == 2);
  CHECK(json_of(run("library info " + db + " --json"))["styles"][""] == 2);  // scans carry no labels
  // The same scans again (a second journal of the same meshes) are the same inputs.
  const fs::path second = d / "second.journal";
  REQUIRE(run("serve --simulate " + (d / "set01_pawn.glb").string() + " --journal " + second.string()).code == 0);
  CHECK(json_of(run("library add " + db + " " + second.string() + " --descriptors outline --quiet --json"))["skipped"] == 1);
  // Export lists files only.
  const Run exported = run("library export " + db + " " + (d / "out.csv").string());
  CHECK(exported.code == 0);
  CHECK(exported.out.find("0 shapes (2 scans of journals left out") != std::string::npos);
  CHECK(run("library remove " + db + " " + fs::weakly_canonical(journal).string() + "#1").code == 0);
  CHECK(json_of(run("library info " + db + " --json"))["shapes"] == 1);
  fs::remove_all(d);
}

TEST_CASE("library: the shards of one add, merged in shard order, are the library one add over every input makes") {
  const fs::path d = chess_folder("shards", 2);  // 10 inputs: shards of 3, 3 and 4
  const std::string manifest = (d / "manifest.csv").string(), whole = (d / "whole.db").string(), merged = (d / "merged.db").string();
  REQUIRE(json_of(run("library add " + whole + " " + manifest + " --descriptors outline --threads 2 --quiet --json"))["added"] == 10);
  std::string shard_files;
  int inputs = 0;
  for (int i = 0; i < 3; ++i) {
    const std::string shard = (d / ("shard" + std::to_string(i) + ".db")).string();
    const nlohmann::json r =
        json_of(run("library add " + shard + " " + manifest + " --descriptors outline --shard " + std::to_string(i) + "/3 --quiet --json"));
    CHECK(r["shard"]["all_inputs"] == 10);
    CHECK(r["inputs"] == (i < 2 ? 3 : 4));
    CHECK(r["added"] == r["inputs"]);
    inputs += r["inputs"].get<int>();
    shard_files += " " + shard;
  }
  CHECK(inputs == 10);
  const nlohmann::json m = json_of(run("library merge " + merged + shard_files + " --json"));
  CHECK(m["added"] == 10);
  CHECK(m["skipped"] == 0);
  REQUIRE(m["shards"].size() == 3);
  CHECK(library_rows(merged) == library_rows(whole));  // ids, sources, hashes, labels and feature bytes
  // Merged again: nothing added; into the whole library: everything there already.
  CHECK(json_of(run("library merge " + merged + shard_files + " --json"))["skipped"] == 10);
  CHECK(json_of(run("library merge " + whole + shard_files + " --json"))["added"] == 0);
  CHECK(library_rows(merged) == library_rows(whole));
  // A library merged into itself is refused.
  CHECK(run("library merge " + merged + " " + merged).code == 2);
  fs::remove_all(d);
}
