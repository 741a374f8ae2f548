#pragma once
// Runs the mpscave binary (MPSCAVE_BINARY, set by CMake) with arguments and an optional environment or
// wrapper prefix (e.g. "XR_RUNTIME_JSON=... " or "xvfb-run -a"); returns its exit code and what it printed.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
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

/// Starts mpscave with `arguments` in the background, waits (up to 120 s) until `ready` exists, sends it
/// `signal` ("INT", "TERM") and returns its exit code and output (a script and log in `scratch`, removed
/// after).
inline Result runInterrupted(const std::string& arguments, const std::filesystem::path& ready,
                             const char* signal, const std::filesystem::path& scratch) {
  const std::filesystem::path script = scratch / "interrupt.sh", log = scratch / "interrupt.log";
  std::ofstream(script) << MPSCAVE_BINARY << " " << arguments << " > '" << log.string() << "' 2>&1 &\n"
                        << "pid=$!\nfor i in $(seq 1200); do [ -e '" << ready.string()
                        << "' ] && break; sleep 0.1; done\nkill -" << signal << " $pid\nwait $pid\ncode=$?\n"
                        << "cat '" << log.string() << "'\nexit $code\n";
  Result r;
  FILE* pipe = popen(("bash '" + script.string() + "' 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::filesystem::remove(script);
  std::filesystem::remove(log);
  return r;
}

}  // namespace mpscave::test
