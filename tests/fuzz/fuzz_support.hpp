#pragma once
// Shared by the fuzz targets. A parser under fuzzing may reject its input only with
// std::invalid_argument (sepmon::InputError derives from it: the CLI's exit code 2, "bad input");
// any other exception escapes to libFuzzer, which reports it as a finding, like a crash or a
// sanitizer report.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>

namespace sepmon::fuzz {

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// Writes the input to a per-process scratch file (for readers that take a path) and returns it.
inline std::string scratchFile(const std::uint8_t* data, std::size_t size, const char* suffix) {
  const std::string path = "/tmp/sepmon_fuzz_" + std::to_string(::getpid()) + suffix;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Runs `parse`; a rejection as bad input is fine, everything else is a finding.
template <class F>
void rejectOnlyAsBadInput(F&& parse) {
  try {
    parse();
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace sepmon::fuzz
