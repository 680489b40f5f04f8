// Model files (`turnstyle train`) on disk: the core's serialize / deserialize_model with the
// file handling around them.
#pragma once
#include <filesystem>

#include "turnstyle/base/status.h"
#include "turnstyle/decide/model.h"

namespace turnstyle::io {

/// Reads and validates a model file (at most 1 GiB); errors name the path.
Result<Model> read_model_file(const std::filesystem::path& path);

}  // namespace turnstyle::io
