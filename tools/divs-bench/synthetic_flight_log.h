#pragma once
// A synthetic divsd flight log of realistic rates and sizes, written through the project's own
// writers: a short teach, then a replay of the same route (divs-report-bench, and the review
// tests on a smaller one of the same shape). Rates: the command loop at 50 Hz (velocity
// command, wheel set-point, loop timing), odometry at 100 Hz, 300 CAN frames/s, 20 selected
// frames/s (replay: estimate, change, shift (±25) and floor vectors of 50 bins, a 160×120
// thumbnail; teach: change vector and thumbnail), a 80×60 change image every 4th selected
// frame, and the route events.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace divsnav::bench {

/// \brief What writeSyntheticFlightLog() wrote.
struct SyntheticFlightLog {
  std::uint64_t messages = 0;
  std::uint64_t replay_frames = 0;         ///< /divs/drift_estimate messages
  std::uint64_t replay_estimates = 0;      ///< of those, with status "estimate"
  std::uint64_t replay_change_images = 0;  ///< /divs/change_image, replay
  std::uint64_t teach_change_images = 0;   ///< /divs/change_image, teach
  std::uint64_t can_frames = 0;
  std::uint64_t bytes = 0;         ///< the file's size
  double replay_distance_m = 0.0;  ///< odometry distance of the replay
};

/// Selected frames per second, and every how many a change image is logged.
inline constexpr int kSelectedFramesPerS = 20;
inline constexpr int kChangeImageEvery = 4;
/// The command loop's, the odometry's and the CAN bus's rates.
inline constexpr int kLoopHz = 50;
inline constexpr int kOdometryHz = 100;
inline constexpr int kCanFramesPerS = 300;
/// The robot's speed on the route, m/s.
inline constexpr double kSpeedMps = 0.3;

/// \brief Writes \a path: a teach of \a teach_s seconds of route "corridor", then its replay
/// of \a replay_s seconds (finalized MCAP; an existing \a path is replaced). Not real-time safe.
/// \return an error sentence, or the counts.
[[nodiscard]] std::optional<std::string> writeSyntheticFlightLog(const std::filesystem::path& path,
                                                                 double teach_s, double replay_s,
                                                                 SyntheticFlightLog& written);

}  // namespace divsnav::bench
