// `turnstyle synth shapes|chess|teeth -o DIR [--seed N] [--draco] [--sets N]`: synthetic datasets
// as files with a manifest.csv.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/synth/synthetic.h"

namespace turnstyle::cli {

namespace {

/// Writes a dataset folder: every shape as a Draco GLB, then the manifest.
class DatasetWriter {
 public:
  static Result<DatasetWriter> create(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Status(ErrorCode::kIoError, "cannot create '" + dir.string() + "'");
    return DatasetWriter(dir);
  }
  Status add(const std::string& file, const std::string& style, const std::string& function, const Mesh& mesh) {
    io::WriteOptions options;
    options.draco = true;
    TS_ASSIGN_OR_RETURN(std::vector<std::uint8_t> bytes, io::encode_glb(mesh, options));
    TS_RETURN_IF_ERROR(io::write_file_bytes(dir_ / file, bytes));
    entries_.push_back({file, dir_ / file, style, function, static_cast<int>(entries_.size()) + 2});
    return Status();
  }
  Result<std::vector<io::ManifestEntry>> finish() {
    const std::string manifest = io::format_manifest(entries_);
    TS_RETURN_IF_ERROR(io::write_file_bytes(dir_ / "manifest.csv", std::span(reinterpret_cast<const std::uint8_t*>(manifest.data()), manifest.size())));
    return std::move(entries_);
  }

 private:
  explicit DatasetWriter(std::filesystem::path dir) : dir_(std::move(dir)) {}
  std::filesystem::path dir_;
  std::vector<io::ManifestEntry> entries_;
};

}  // namespace

Result<std::vector<io::ManifestEntry>> write_chess_dataset(const std::filesystem::path& dir, std::uint64_t seed, int sets,
                                                           bool multipart) {
  if (sets < 2 || sets > 99) return Status(ErrorCode::kInvalidArgument, "--sets needs 2..99 sets");
  TS_ASSIGN_OR_RETURN(DatasetWriter out, DatasetWriter::create(dir));
  const int outlier = sets / 2;  // one "babushka" set, as the thesis's 024
  for (int s = 0; s < sets; ++s) {
    synth::ChessStyle style = synth::random_chess_style(seed * 1000 + static_cast<std::uint64_t>(s), s == outlier);
    style.separate_head = multipart;
    const std::string name = (s < 9 ? "set0" : "set") + std::to_string(s + 1);
    for (int f = 0; f < synth::kChessPieces; ++f) {
      const auto piece = static_cast<synth::ChessPiece>(f);
      const Mesh scan = synth::scanned_chess_piece(piece, style, seed * 7919 + static_cast<std::uint64_t>(s * 31 + f));
      TS_RETURN_IF_ERROR(out.add(name + "_" + synth::chess_piece_name(piece) + ".glb", name, synth::chess_piece_name(piece), scan));
    }
  }
  return out.finish();
}

Result<std::vector<io::ManifestEntry>> write_teeth_dataset(const std::filesystem::path& dir, std::uint64_t seed, bool mirror_copies) {
  TS_ASSIGN_OR_RETURN(DatasetWriter out, DatasetWriter::create(dir));
  constexpr int kMouths = 6, kDuplicateOf = 3, kDuplicate = 5;  // F is D, meshed differently
  for (int mouth = 0; mouth < kMouths; ++mouth) {
    const int source = mouth == kDuplicate ? kDuplicateOf : mouth;
    synth::MouthStyle style = synth::random_mouth_style(seed * 100 + static_cast<std::uint64_t>(source));
    if (mirror_copies) style.side_variation = 0.0;
    for (int side = 0; side < 2; ++side) {
      const std::string name(1, static_cast<char>((side == 0 ? 'A' : 'a') + mouth));
      for (int t = 0; t < synth::kToothTypes; ++t) {
        const auto type = static_cast<synth::ToothType>(t);
        const std::uint64_t scan_seed = seed * 7777 + static_cast<std::uint64_t>(mouth * 100 + side * 20 + t);
        Mesh crown = synth::tooth_crown(type, style, side == 1, mouth == kDuplicate ? 1 : 0);
        crown = synth::add_vertex_noise(crown, 0.002, scan_seed);
        crown = synth::transform_mesh(crown, synth::random_similarity(scan_seed + 1, 3.0, 0.8, 1.25));
        TS_RETURN_IF_ERROR(out.add(name + "_" + synth::tooth_type_name(type) + ".glb", name, synth::tooth_type_name(type), crown));
      }
    }
  }
  return out.finish();
}

namespace {
Result<std::uint64_t> seed_flag(const Args& args) {
  const auto v = args.value("--seed");
  if (!v) return std::uint64_t{1};
  char* end = nullptr;
  const unsigned long long n = std::strtoull(v->c_str(), &end, 10);
  if (end == v->c_str() || *end != 0 || (*v)[0] == '-') return Status(ErrorCode::kInvalidArgument, "--seed needs a non-negative integer");
  return static_cast<std::uint64_t>(n);
}
}  // namespace

int cmd_synth(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"-o", "--seed", "--sets"}, {"--draco", "--multipart", "--mirror-copies"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1) return usage_error("synth needs a dataset name (shapes, chess)");
  if (args->positional[0] == "chess") {
    const auto out = args->value("-o");
    if (!out) return usage_error("synth needs -o DIR");
    auto seed = seed_flag(*args);
    if (!seed.ok()) return fail(seed.status());
    const int sets = args->value("--sets") ? std::atoi(args->value("--sets")->c_str()) : 9;
    auto entries = write_chess_dataset(*out, *seed, sets, args->has("--multipart"));
    if (!entries.ok()) return fail(entries.status());
    std::cerr << "wrote " << entries->size() << " chess pieces (" << sets << " sets × 5) and manifest.csv to " << *out << '\n';
    return 0;
  }
  if (args->positional[0] == "teeth") {
    const auto out = args->value("-o");
    if (!out) return usage_error("synth needs -o DIR");
    auto seed = seed_flag(*args);
    if (!seed.ok()) return fail(seed.status());
    auto entries = write_teeth_dataset(*out, *seed, args->has("--mirror-copies"));
    if (!entries.ok()) return fail(entries.status());
    std::cerr << "wrote " << entries->size() << " teeth (6 mouths × 2 sides × 10 types; F is D meshed differently) and manifest.csv to " << *out << '\n';
    return 0;
  }
  if (args->positional[0] != "shapes") {
    return usage_error("unknown dataset '" + args->positional[0] + "' (shapes, chess, teeth)");
  }
  const auto out = args->value("-o");
  if (!out) return usage_error("synth needs -o DIR");
  auto seed_value = seed_flag(*args);
  if (!seed_value.ok()) return fail(seed_value.status());
  std::uint64_t seed = *seed_value;
  std::error_code ec;
  std::filesystem::create_directories(*out, ec);
  if (ec) return fail(Status(ErrorCode::kIoError, "cannot create '" + *out + "'"));
  std::ofstream manifest(std::filesystem::path(*out) / "manifest.csv");
  manifest << "path,style,function\n";
  io::WriteOptions options;
  options.draco = args->has("--draco");
  for (const auto& name : synthetic_names()) {
    if (name == "broken") continue;
    auto m = load_mesh("synth:" + name);
    if (!m.ok()) return fail(m.status());
    // A "scan": random pose and scale, so that files are not all at the origin.
    const Mesh posed = synth::transform_mesh(m->mesh, synth::random_similarity(seed++, 1.0, 0.5, 2.0));
    const std::string file = name + ".glb";
    auto bytes = io::encode_glb(posed, options);
    if (!bytes.ok()) return fail(bytes.status());
    Status s = io::write_file_bytes(std::filesystem::path(*out) / file, *bytes);
    if (!s.ok()) return fail(s);
    manifest << file << ",synthetic," << name << '\n';
  }
  if (!manifest) return fail(Status(ErrorCode::kIoError, "cannot write the manifest"));
  std::cerr << "wrote " << synthetic_names().size() - 1 << " shapes and manifest.csv to " << *out << '\n';
  return 0;
}

}  // namespace turnstyle::cli
