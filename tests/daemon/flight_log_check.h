#pragma once
// The independent reader's verdict on flight-log files: tests/log/check_flight_log.cjs run by
// Node.js on @mcap/core (DIVSNAV_NODE, DIVSNAV_NODE_DIR and DIVSNAV_FLIGHT_LOG_CHECK are
// compiled in by CMake).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "divsd_process.h"

namespace divsnav::test {

/// One JSON object per file (see check_flight_log.cjs), in the order given; a failing run's
/// output in \a output.
inline std::vector<nlohmann::json> checkFlightLogs(const std::vector<std::filesystem::path>& files,
                                                   std::string* output = nullptr) {
  std::vector<std::string> argv = {DIVSNAV_NODE, DIVSNAV_FLIGHT_LOG_CHECK, DIVSNAV_NODE_DIR};
  for (const std::filesystem::path& f : files) {
    argv.push_back(f.string());
  }
  const CommandResult r = runCommand(argv, std::filesystem::temp_directory_path());
  if (output != nullptr) {
    *output = r.out + r.err;
  }
  std::vector<nlohmann::json> out;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    out.push_back(nlohmann::json::parse(line, nullptr, false));
  }
  return out;
}

/// The finalized segments (*.mcap) directly in \a dir, sorted.
inline std::vector<std::filesystem::path> flightLogSegments(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".mcap" &&
        entry.path().filename().string().starts_with("divsd-")) {
      out.push_back(entry.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace divsnav::test
