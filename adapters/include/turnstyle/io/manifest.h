// Dataset manifests (docs/DESIGN.md "Contracts"): `manifest.csv` with the header
// `path,style,function`, paths relative to the manifest's folder, an empty label meaning
// unknown. Fields may be double-quoted (a quote inside is doubled), as RFC 4180 says.
#pragma once
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>
#include "turnstyle/base/status.h"

namespace turnstyle::io {

struct ManifestEntry {
  std::string path;             ///< as written in the manifest
  std::filesystem::path file;   ///< resolved against the manifest's folder
  std::string style, function;  ///< "" = unknown
  int line = 0;                 ///< 1-based line in the manifest
};

/// Parses manifest text; `folder` resolves relative paths. Errors name the line: a missing or
/// wrong header, a row without exactly three fields, an empty path, an unterminated quote.
Result<std::vector<ManifestEntry>> parse_manifest(std::string_view text, const std::filesystem::path& folder);
/// Reads and parses a manifest file (at most 64 MiB).
Result<std::vector<ManifestEntry>> read_manifest(const std::filesystem::path& file);
/// The source a library records for a file: its absolute path with symbolic links and dot
/// segments resolved (std::filesystem::weakly_canonical), or the path as given when that fails.
std::string library_source(const std::filesystem::path& file);
/// Manifest text for entries (their `path`, style and function), quoting where needed.
std::string format_manifest(const std::vector<ManifestEntry>& entries);

}  // namespace turnstyle::io
