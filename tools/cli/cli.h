// Internal to the turnstyle CLI: argument handling shared by the subcommands.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "turnstyle/io/format.h"
#include "turnstyle/status.h"

namespace turnstyle::cli {

/// Positional arguments and --flags (a flag takes the next word as its value when listed in
/// `with_value`).
struct Args {
  std::vector<std::string> positional;
  std::vector<std::pair<std::string, std::string>> flags;

  bool has(const std::string& flag) const;
  std::optional<std::string> value(const std::string& flag) const;
};

Result<Args> parse_args(const std::vector<std::string>& argv, const std::vector<std::string>& with_value,
                        const std::vector<std::string>& switches);

/// A mesh from a path, or a built-in synthetic one named "synth:NAME" (see synthetic_names()).
Result<io::ImportedMesh> load_mesh(const std::string& spec, const io::ReadOptions& options = {});
std::vector<std::string> synthetic_names();

/// Writes JSON to stdout (compact unless pretty).
void print_json(const nlohmann::json& j);

int cmd_info(const std::vector<std::string>& args);
int cmd_synth(const std::vector<std::string>& args);
int cmd_demo(const std::vector<std::string>& args);
int cmd_analyze(const std::vector<std::string>& args);
int cmd_outline(const std::vector<std::string>& args);

/// Prints "turnstyle: <message>" to stderr and returns the exit code for it.
int fail(const Status& status);
int usage_error(const std::string& message);

}  // namespace turnstyle::cli
