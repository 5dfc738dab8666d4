#include "sim_robot_devices.h"

#include <array>
#include <utility>

#include "divsnav/common/cpu_affinity.h"
#include "divsnav/sim/scenario.h"

namespace divsnav::daemon {

namespace {

/// divsctl sim … over the live simulated robot.
class LiveSimControl final : public SimControl {
 public:
  explicit LiveSimControl(sim::LiveRobot& robot) : robot_(robot) {}
  std::optional<std::string> pressButton(bool long_press) override {
    if (!robot_.pressButton(long_press)) {
      return "the simulated button is still pressed";
    }
    return std::nullopt;
  }
  std::optional<std::string> injectFault(std::string_view kind, double duration_s) override {
    const std::optional<sim::LiveFault> fault = sim::parseLiveFault(kind);
    if (!fault) {
      return "unknown fault kind '" + std::string(kind) + "'";
    }
    return robot_.injectFault(*fault, duration_s);
  }
  std::optional<std::string> place(double heading_deg, double lateral_m) override {
    return robot_.place(heading_deg, lateral_m);
  }
  void setTeaching(bool teaching) override { (void)robot_.setTeaching(teaching); }
  [[nodiscard]] Truth truth() const override {
    const sim::LiveTruth t = robot_.truth();
    Truth out;
    out.lateral_error_m = t.lateral_error_m;
    out.heading_error_deg = t.heading_error_deg;
    out.along_track_error_m = t.along_track_error_m;
    out.have_taught_path = t.have_taught_path;
    out.operator_done = t.operator_done;
    return out;
  }

 private:
  sim::LiveRobot& robot_;
};

}  // namespace

DaemonDevices SimRobotDevices::devices() const {
  return DaemonDevices{&robot->camera(), &robot->bus(), &robot->button(), &robot->clock(),
                       control.get()};
}

std::optional<SimRobotDevices> makeSimRobotDevices(const std::string& scenario_file, double speed,
                                                   DaemonSettings& settings, std::string* error) {
  const std::optional<sim::Scenario> scenario = sim::loadScenario(scenario_file, error);
  if (!scenario) {
    return std::nullopt;
  }
  SimRobotDevices out;
  sim::LiveRobotOptions options;
  // The world and the daemon's time-critical threads share one CPU (LiveRobotOptions::
  // world_cpu says why); estimation keeps the others.
  if (const std::optional<common::AllowedCpus> cpus = common::allowedCpus();
      cpus && cpus->count >= 2) {
    options.world_cpu = cpus->first;
    settings.realtime.time_critical_cpu = cpus->first;
  }
  out.robot = sim::LiveRobot::create(*scenario, speed, error, options);
  if (!out.robot) {
    *error = "simulated robot: " + *error;
    return std::nullopt;
  }
  settings.divs = scenario->divs;
  settings.nav = scenario->nav;
  settings.frame_width = scenario->camera.width;
  settings.frame_height = scenario->camera.height;
  settings.camera_hfov_deg = scenario->camera.hfov_deg;
  settings.geometry = scenario->robot.geometry;
  settings.max_route_frames = static_cast<std::size_t>(sim::routeLength_m(scenario->route) * 2.0 /
                                                       scenario->divs.selection_distance_m) +
                              1000;
  if (auto e = out.robot->start()) {
    *error = "simulated robot: " + *e;
    return std::nullopt;
  }
  out.control = std::make_unique<LiveSimControl>(*out.robot);
  return out;
}

}  // namespace divsnav::daemon
