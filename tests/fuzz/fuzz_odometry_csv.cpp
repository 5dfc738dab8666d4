// Fuzz target: the odometry.csv parser of sequence folders. Any input must either parse into
// rows that satisfy the parser's promises or be refused with one line naming the place.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "divsnav/common/sequence_folder.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<divsnav::common::OdometryRow> rows;
  std::string error;
  if (divsnav::common::parseOdometryCsv(text, "odometry.csv", rows, &error)) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i];
      if (!std::isfinite(r.time_s) || !std::isfinite(r.distance_m) || !std::isfinite(r.x_m) ||
          !std::isfinite(r.y_m) || !std::isfinite(r.theta_rad)) {
        std::abort();  // the parser promised finite numbers
      }
      if (i > 0 && (r.distance_m < rows[i - 1].distance_m || r.time_s < rows[i - 1].time_s)) {
        std::abort();  // … and non-decreasing distance and time
      }
    }
  } else if (error.empty() || error.find('\n') != std::string::npos ||
             error.rfind("odometry.csv:", 0) != 0) {
    std::abort();  // a refusal is one line that names the file and line
  }
  return 0;
}
