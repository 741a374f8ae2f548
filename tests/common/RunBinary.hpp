#pragma once
// Runs the mpscave binary (MPSCAVE_BINARY, set by CMake) with arguments and an optional environment or
// wrapper prefix (e.g. "XR_RUNTIME_JSON=... " or "xvfb-run -a"); returns its exit code and what it printed.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace mpscave::test {

struct Result {
  int code = -1;
  std::string output;  ///< stdout and stderr
};

inline Result run(const std::string& arguments, const std::string& environment = "") {
  const std::string command = (environment.empty() ? "" : environment + " ") + std::string(MPSCAVE_BINARY) +
                              " " + arguments + " 2>&1";
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace mpscave::test
