// `turnstyle synth shapes -o DIR [--seed N] [--draco]`: the built-in shapes as files.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli.h"
#include "turnstyle/io/gltf.h"
#include "turnstyle/io/mesh_io.h"
#include "turnstyle/synthetic.h"

namespace turnstyle::cli {

int cmd_synth(const std::vector<std::string>& argv) {
  auto args = parse_args(argv, {"-o", "--seed"}, {"--draco"});
  if (!args.ok()) return usage_error(args.status().message());
  if (args->positional.size() != 1) return usage_error("synth needs a dataset name (shapes)");
  if (args->positional[0] != "shapes") {
    return fail(Status(ErrorCode::kUnsupported, "synth '" + args->positional[0] + "' is not available yet (only: shapes)"));
  }
  const auto out = args->value("-o");
  if (!out) return usage_error("synth needs -o DIR");
  std::uint64_t seed = 1;
  if (auto s = args->value("--seed")) {
    try {
      seed = std::stoull(*s);
    } catch (...) {
      return usage_error("--seed needs a non-negative integer");
    }
  }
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
