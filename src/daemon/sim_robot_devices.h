#pragma once
// `divsd --sim`: the simulated robot's devices for the daemon, and divsctl's `sim` commands
// over it.

#include <memory>
#include <optional>
#include <string>

#include "divsnav/daemon/daemon.h"
#include "divsnav/daemon/sim_control.h"
#include "divsnav/sim/live_robot.h"

namespace divsnav::daemon {

/// \brief The live simulated robot of a scenario, running, with its SimControl.
struct SimRobotDevices {
  std::unique_ptr<sim::LiveRobot> robot;
  std::unique_ptr<SimControl> control;
  [[nodiscard]] DaemonDevices devices() const;
};

/// \brief Loads \a scenario_file, builds its world and starts the simulated robot at \a speed
/// times wall time. The method's parameters, the camera and the robot geometry of \a settings
/// become the scenario's (the simulated robot runs as divs-sim runs it).
/// \return std::nullopt with \a error (one line) when the scenario is bad or the world fails.
[[nodiscard]] std::optional<SimRobotDevices> makeSimRobotDevices(const std::string& scenario_file,
                                                                 double speed,
                                                                 DaemonSettings& settings,
                                                                 std::string* error);

}  // namespace divsnav::daemon
