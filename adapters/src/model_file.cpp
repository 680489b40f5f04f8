#include "turnstyle/io/model_file.h"

#include "turnstyle/io/mesh_io.h"

namespace turnstyle::io {

Result<Model> read_model_file(const std::filesystem::path& path) {
  TS_ASSIGN_OR_RETURN(std::vector<std::uint8_t> bytes, read_file_bytes(path, std::size_t{1} << 30));
  auto model = deserialize_model(bytes);
  if (!model.ok()) return model.status().with_context(path.string());
  return model;
}

}  // namespace turnstyle::io
