// A per-process path in the temporary directory for a test's file, removed first.
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>

namespace turnstyle::test {

/// temp_directory/turnstyle_<name>_<pid><extension>, with nothing there.
inline std::filesystem::path temp_path(const std::string& name, const std::string& extension = ".journal") {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / ("turnstyle_" + name + "_" + std::to_string(::getpid()) + extension);
  std::filesystem::remove(p);
  return p;
}

}  // namespace turnstyle::test
