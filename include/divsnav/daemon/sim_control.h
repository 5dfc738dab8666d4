#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace divsnav::daemon {

/// \brief What `divsd --sim` lets divsctl do to its simulated robot (`divsctl sim …`, DESIGN.md
/// §4), and what the daemon tells the simulation. Implemented over sim::LiveRobot by divsd's
/// main; the daemon itself never knows the simulator. Called from the control thread only.
class SimControl {
 public:
  /// \brief Ground truth of the simulated robot against the taught path (+ = left).
  struct Truth {
    double lateral_error_m = 0.0;
    double heading_error_deg = 0.0;
    double along_track_error_m = 0.0;
    bool have_taught_path = false;
    bool operator_done = false;  ///< teaching: the simulated operator reached the route's end
  };

  virtual ~SimControl() = default;
  SimControl() = default;
  SimControl(const SimControl&) = delete;
  SimControl& operator=(const SimControl&) = delete;
  SimControl(SimControl&&) = delete;
  SimControl& operator=(SimControl&&) = delete;
  /// \brief Presses the simulated teach button. \return why not, or std::nullopt.
  virtual std::optional<std::string> pressButton(bool long_press) = 0;
  /// \brief Injects \a kind (camera_stale, odometry_stale, heartbeat_lost, bus_off,
  /// camera_blank) for \a duration_s seconds of simulated time.
  virtual std::optional<std::string> injectFault(std::string_view kind, double duration_s) = 0;
  /// \brief Moves the robot relative to the taught route's start (before a replay).
  virtual std::optional<std::string> place(double heading_deg, double lateral_m) = 0;
  /// \brief The daemon's mode changed to or from teaching: the simulated operator drives the
  /// scenario's route while it teaches.
  virtual void setTeaching(bool teaching) = 0;
  [[nodiscard]] virtual Truth truth() const = 0;
};

}  // namespace divsnav::daemon
