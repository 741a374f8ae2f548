#pragma once
// Shared by the fuzz targets (libFuzzer): the input as text, or written to a file for the loaders that
// read paths. A target returns normally for every input its loader refuses with the project's own error;
// anything else (a crash, a sanitizer report, another exception, a hang) is a finding.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace mpscave::fuzz {

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// The input written to a file of this process's own (one name per suffix, rewritten each call).
inline std::string asFile(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp ? tmp : "/tmp") + "/mpscave_fuzz_" + std::to_string(getpid()) + suffix;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                static_cast<std::streamsize>(size));
  return path;
}

}  // namespace mpscave::fuzz
