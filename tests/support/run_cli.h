// Running the `turnstyle` program from a test: TURNSTYLE_CLI_PATH is defined by CMake.
#pragma once
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include <doctest/doctest.h>

namespace turnstyle::test {

struct Run {
  int code = -1;
  std::string out;
};

/// Runs a shell command (its stderr discarded), capturing stdout and the exit code.
inline Run run_shell(const std::string& shell_command) {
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
inline Run run(const std::string& args) { return run_shell(std::string(TURNSTYLE_CLI_PATH) + " " + args); }

}  // namespace turnstyle::test
