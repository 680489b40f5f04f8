// The benchmarks' command lines: `--help` (or `-h`) anywhere prints the usage on stdout and
// exits 0, and an argument starting with '-' where a positional one (a count, a folder) is due
// is refused with the usage on stderr and exit 2 — `bench_library --help` never fills a folder
// named "--help".
#pragma once
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace turnstyle::bench {

/// Exits 0 after printing `usage` when any argument is --help or -h.
inline void answer_help(int argc, char** argv, const char* usage) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf("%s\n", usage);
      std::exit(0);
    }
  }
}

/// Exits 2 after printing `usage` on stderr (a bad or missing argument).
[[noreturn]] inline void refuse(const char* usage) {
  std::fprintf(stderr, "%s\n", usage);
  std::exit(2);
}

/// argv[i] as a positional argument, or `fallback` when there are fewer arguments; refuses
/// one that looks like an option.
inline const char* positional(int argc, char** argv, int i, const char* fallback, const char* usage) {
  if (i >= argc) return fallback;
  if (argv[i][0] == '-' && argv[i][1] != '\0') refuse(usage);
  return argv[i];
}

/// Whether `name` is among the arguments; it is taken out of them, so the positional ones keep
/// their places.
inline bool take_flag(int& argc, char** argv, const char* name) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], name) != 0) continue;
    for (int j = i; j + 1 < argc; ++j) argv[j] = argv[j + 1];
    --argc;
    return true;
  }
  return false;
}

}  // namespace turnstyle::bench
