#pragma once

#include <optional>
#include <string>
#include <vector>

#include "divsnav/core/params.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/sim/camera_model.h"
#include "divsnav/sim/conditions.h"
#include "divsnav/sim/robot_model.h"
#include "divsnav/sim/world.h"

namespace divsnav::sim {

/// \brief One piece of a route: a straight run or an arc (turn_deg ≠ 0).
struct RouteSegment {
  double length_m = 0.0;  ///< straight: length; ignored for arcs
  double turn_deg = 0.0;  ///< arc: heading change, degrees, positive = left
  double radius_m = 0.0;  ///< arc: radius, metres (> 0)
};

/// \brief Everything one `divs-sim run` needs: world, route, robot, both traversals, control.
///
/// Parsed from TOML by parseScenario() (keys in config/scenarios/README.md and in the
/// commented example files); defaults are the paper's setting: a 10 m straight corridor run
/// at 0.3 m/s, 640 × 480 at 30 fps.
struct Scenario {
  std::string name;   ///< file stem, for reports
  WorldConfig world;  ///< route polyline filled in from `route`
  CameraModel camera;
  double camera_fps = 30.0;
  std::vector<RouteSegment> route;  ///< [route] length_m or segments
  RobotConfig robot;

  double teach_speed_mps = 0.3;
  double teach_initial_turn_deg = 0.0;  ///< in-place turn before the teach (Fig. 8 paths)
  Conditions teach_conditions;

  double replay_heading_offset_deg = 0.0;       ///< initial in-place turn of the replay, + = left
  double replay_lateral_offset_m = 0.0;         ///< initial sideways offset, + = left
  double replay_wheel_radius_error = 0.0;       ///< both wheels' true radius · (1 + this), replay
  double replay_wheel_radius_difference = 0.0;  ///< right − left relative radius, replay
  Conditions replay_conditions;
  /// Replay camera fault ("none", "frozen", "blank") from replay_camera_fault_after_m on.
  std::string replay_camera_fault = "none";
  double replay_camera_fault_after_m = 0.0;  ///< travelled distance of its onset, metres

  nav::NavParams nav;
  core::DivsParams divs;
  double timeout_factor = 3.0;  ///< replay gives up after this × the teach duration
};

/// \brief Parses a scenario from the TOML text \a text (named \a source in errors).
/// \param[out] error "source:line: message" on failure (unknown key, wrong type, bad value).
[[nodiscard]] std::optional<Scenario> parseScenario(const std::string& text,
                                                    const std::string& source, std::string* error);
/// \brief Reads and parses the scenario file \a path.
[[nodiscard]] std::optional<Scenario> loadScenario(const std::string& path, std::string* error);

/// \brief The route as a dense polyline (one point every \a step_m), starting at the origin
/// heading +x, in the world frame.
[[nodiscard]] std::vector<msg::Pose2> routePolyline(const std::vector<RouteSegment>& route,
                                                    double step_m = 0.05);
/// \brief Total length of the route, metres.
[[nodiscard]] double routeLength_m(const std::vector<RouteSegment>& route);

}  // namespace divsnav::sim
