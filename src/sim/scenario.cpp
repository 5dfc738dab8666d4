#include "divsnav/sim/scenario.h"

#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <sstream>

#include "divsnav/config/table_reader.h"

namespace divsnav::sim {

namespace {

using config::lineOf;
using config::TableReader;

void readConditions(TableReader& r, Conditions& c) {
  r.number("lighting_gain", c.illumination_gain, 0.01, 100.0);
  r.number("lighting_gamma", c.gamma, 0.05, 20.0);
  r.number("light_direction_deg", c.light_direction_deg, -360.0, 360.0);
  r.number("noise_sigma", c.noise_sigma, 0.0, 100.0);
  r.number("auto_exposure_step", c.auto_exposure_step, 0.0, 1.0);
  r.integer("moving_objects", c.moving_objects, 0, 64);
  r.number("removed_objects_fraction", c.removed_objects_fraction, 0.0, 1.0);
  r.boolean("doors_open", c.doors_open);
  r.nonNegative("seed", c.seed);
}

// Every reader of one scenario shares its Diagnostics: after the first error the readers do
// nothing, and each step below returns early instead of working on a half-read table.
void parseRoute(const toml::table& table, Scenario& s, config::Diagnostics& diagnostics) {
  TableReader r(table, "route", diagnostics);
  double length_m = -1.0;
  r.number("length_m", length_m, 0.1, 10000.0);
  const toml::node* segments = r.take("segments");
  r.finish();
  if (!r.ok()) {
    return;
  }
  if (length_m > 0.0 && segments != nullptr) {
    r.failAtTable("route: give either length_m or segments, not both");
    return;
  }
  if (segments == nullptr) {
    s.route = {RouteSegment{length_m > 0.0 ? length_m : 10.0, 0.0, 0.0}};
    return;
  }
  const toml::array* list = segments->as_array();
  if (list == nullptr || list->empty()) {
    diagnostics.fail(lineOf(*segments), "route.segments must be a non-empty array of tables");
    return;
  }
  s.route.clear();
  for (const toml::node& item : *list) {
    const toml::table* t = item.as_table();
    if (t == nullptr) {
      diagnostics.fail(lineOf(item), "route.segments entries must be tables");
      return;
    }
    TableReader sr(*t, "route.segments[]", diagnostics);
    RouteSegment seg;
    double straight = -1.0;
    sr.number("length_m", straight, 0.01, 10000.0);
    sr.number("turn_deg", seg.turn_deg, -720.0, 720.0);
    sr.number("radius_m", seg.radius_m, 0.05, 1000.0);
    sr.finish();
    if (!sr.ok()) {
      return;
    }
    const bool is_arc = seg.turn_deg != 0.0;
    if (is_arc == (straight > 0.0)) {
      diagnostics.fail(lineOf(item),
                       "route.segments[]: give length_m (straight) or turn_deg with radius_m");
      return;
    }
    if (is_arc && seg.radius_m <= 0.0) {
      diagnostics.fail(lineOf(item), "route.segments[]: an arc needs radius_m > 0");
      return;
    }
    seg.length_m = is_arc ? 0.0 : straight;
    s.route.push_back(seg);
  }
}

void parseDivs(const toml::table& table, core::DivsParams& p, config::Diagnostics& diagnostics) {
  TableReader r(table, "divs", diagnostics);
  config::readParams(r, [&p](auto&& visit) { core::forEachParam(p, visit); });
  r.finish();
  if (!r.ok()) {
    return;
  }
  if (auto error = core::validate(p)) {
    r.failAtTable("divs: " + *error);
  }
}

void parseControl(const toml::table& table, nav::NavParams& p, config::Diagnostics& diagnostics) {
  TableReader r(table, "control", diagnostics);
  // The camera keys of nav::NavParams::ground are the simulated camera's ([camera]) here.
  for (const char* camera_key :
       {"camera_height", "camera_pitch", "camera_hfov", "camera_forward"}) {
    if (const toml::node* node = r.take(camera_key)) {
      r.fail(*node, std::string(camera_key) + " comes from the [camera] table in a scenario");
      return;
    }
  }
  config::readParams(r, [&p](auto&& visit) { nav::forEachNavParam(p, visit); });
  r.finish();
  if (!r.ok()) {
    return;
  }
  if (auto error = nav::validate(p)) {
    r.failAtTable(*error);
  }
}

void parseTables(const toml::table& root, Scenario& s, config::Diagnostics& diagnostics) {
  using Section = std::function<void(const toml::table&)>;
  const std::map<std::string, Section> sections = {
      {"world",
       [&](const toml::table& t) {
         TableReader r(t, "world", diagnostics);
         if (auto preset = r.text("preset")) {
           if (auto p = parseWorldPreset(*preset)) {
             s.world.preset = *p;
           } else {
             r.fail(*r.take("preset"), "preset must be corridor, entrance or parking");
           }
         }
         r.nonNegative("seed", s.world.seed);
         if (auto dir = r.text("texture_dir")) {
           s.world.texture_dir = *dir;
         }
         r.finish();
       }},
      {"camera",
       [&](const toml::table& t) {
         TableReader r(t, "camera", diagnostics);
         r.integer("width", s.camera.width, 16, 4096);
         r.integer("height", s.camera.height, 16, 4096);
         r.number("hfov_deg", s.camera.hfov_deg, 1.0, 170.0);
         r.number("mount_height_m", s.camera.mount_height_m, 0.01, 5.0);
         r.number("pitch_deg", s.camera.pitch_deg, -59.0, 59.0);
         r.number("forward_offset_m", s.camera.forward_offset_m, -2.0, 2.0);
         r.number("fps", s.camera_fps, 1.0, 1000.0);
         r.finish();
         if (!r.ok()) {
           return;
         }
         if (auto error = s.camera.validate()) {
           r.failAtTable("camera: " + *error);
         }
       }},
      {"route", [&](const toml::table& t) { parseRoute(t, s, diagnostics); }},
      {"robot",
       [&](const toml::table& t) {
         TableReader r(t, "robot", diagnostics);
         double wheel_radius_m = s.robot.geometry.left_wheel_radius_m;
         r.number("wheel_radius_m", wheel_radius_m, 0.01, 1.0);
         s.robot.geometry.left_wheel_radius_m = wheel_radius_m;
         s.robot.geometry.right_wheel_radius_m = wheel_radius_m;
         r.number("track_width_m", s.robot.geometry.track_width_m, 0.05, 3.0);
         r.number("left_radius_error", s.robot.left_radius_error, -0.2, 0.2);
         r.number("right_radius_error", s.robot.right_radius_error, -0.2, 0.2);
         r.number("track_width_error", s.robot.track_width_error, -0.2, 0.2);
         r.number("slip_sigma", s.robot.slip_sigma, 0.0, 0.2);
         r.number("slip_correlation_s", s.robot.slip_correlation_s, 0.001, 100.0);
         r.integer("encoder_counts_per_rev", s.robot.encoder_counts_per_rev, 4, 1 << 24);
         r.number("physics_rate_hz", s.robot.physics_rate_hz, 100.0, 20000.0);
         r.nonNegative("seed", s.robot.seed);
         r.finish();
       }},
      {"teach",
       [&](const toml::table& t) {
         TableReader r(t, "teach", diagnostics);
         r.number("speed_mps", s.teach_speed_mps, 0.05, 2.0);
         r.number("initial_turn_deg", s.teach_initial_turn_deg, -90.0, 90.0);
         readConditions(r, s.teach_conditions);
         r.finish();
         if (!r.ok()) {
           return;
         }
         if (auto error = s.teach_conditions.validate()) {
           r.failAtTable("teach: " + *error);
         }
       }},
      {"replay",
       [&](const toml::table& t) {
         TableReader r(t, "replay", diagnostics);
         r.number("initial_heading_offset_deg", s.replay_heading_offset_deg, -90.0, 90.0);
         r.number("initial_lateral_offset_m", s.replay_lateral_offset_m, -5.0, 5.0);
         r.number("wheel_radius_error", s.replay_wheel_radius_error, -0.2, 0.2);
         r.number("wheel_radius_difference", s.replay_wheel_radius_difference, -0.2, 0.2);
         r.number("timeout_factor", s.timeout_factor, 1.1, 100.0);
         if (const toml::node* node = r.take("camera_fault")) {
           const auto fault = node->value_exact<std::string>();
           if (!fault || (*fault != "none" && *fault != "frozen" && *fault != "blank")) {
             r.fail(*node, "camera_fault must be \"none\", \"frozen\" or \"blank\"");
           } else {
             s.replay_camera_fault = *fault;
           }
         }
         r.number("camera_fault_after_m", s.replay_camera_fault_after_m, 0.0, 1000.0);
         readConditions(r, s.replay_conditions);
         r.finish();
         if (!r.ok()) {
           return;
         }
         if (auto error = s.replay_conditions.validate()) {
           r.failAtTable("replay: " + *error);
         }
       }},
      {"control", [&](const toml::table& t) { parseControl(t, s.nav, diagnostics); }},
      {"divs", [&](const toml::table& t) { parseDivs(t, s.divs, diagnostics); }},
  };
  for (auto&& [key, node] : root) {
    const std::string name(key.str());
    if (name == "name") {
      auto text = node.value_exact<std::string>();
      if (!text) {
        diagnostics.fail(lineOf(node), "name must be a string");
        return;
      }
      s.name = *text;
      continue;
    }
    auto it = sections.find(name);
    if (it == sections.end()) {
      diagnostics.fail(static_cast<int>(key.source().begin.line), "unknown table [" + name + "]");
      return;
    }
    const toml::table* table = node.as_table();
    if (table == nullptr) {
      diagnostics.fail(lineOf(node), "[" + name + "] must be a table");
      return;
    }
    it->second(*table);
    if (!diagnostics.ok()) {
      return;
    }
  }
}

}  // namespace

std::optional<Scenario> parseScenario(const std::string& text, const std::string& source,
                                      std::string* error) {
  Scenario s;
  s.route = {RouteSegment{10.0, 0.0, 0.0}};
  s.replay_conditions.seed = 2;
  s.teach_conditions.seed = 1;
  config::Diagnostics diagnostics(source);
  if (const std::optional<toml::table> root = config::parse(text, diagnostics)) {
    parseTables(*root, s, diagnostics);
  }
  if (const auto& e = diagnostics.error()) {
    if (error != nullptr) {
      *error = e->message;
    }
    return std::nullopt;
  }
  if (auto e = s.robot.validate()) {
    if (error != nullptr) {
      *error = source + ": " + *e;
    }
    return std::nullopt;
  }
  // The navigation sees the simulated camera the way a robot's config describes its own.
  s.nav.ground.camera_height_m = s.camera.mount_height_m;
  s.nav.ground.camera_pitch_deg = s.camera.pitch_deg;
  s.nav.ground.camera_hfov_deg = s.camera.hfov_deg;
  s.nav.ground.camera_forward_m = s.camera.forward_offset_m;
  s.world.route = routePolyline(s.route);
  return s;
}

std::optional<Scenario> loadScenario(const std::string& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error != nullptr) {
      *error = path + ": cannot open the scenario file";
    }
    return std::nullopt;
  }
  std::ostringstream text;
  text << in.rdbuf();
  auto scenario = parseScenario(text.str(), path, error);
  if (scenario && scenario->name.empty()) {
    const auto slash = path.find_last_of('/');
    std::string stem = path.substr(slash == std::string::npos ? 0 : slash + 1);
    const auto dot = stem.rfind('.');
    scenario->name = dot == std::string::npos ? stem : stem.substr(0, dot);
  }
  return scenario;
}

std::vector<msg::Pose2> routePolyline(const std::vector<RouteSegment>& route, double step_m) {
  std::vector<msg::Pose2> points;
  msg::Pose2 p;
  points.push_back(p);
  for (const RouteSegment& seg : route) {
    if (seg.turn_deg == 0.0) {
      const int n = std::max(1, static_cast<int>(std::ceil(seg.length_m / step_m)));
      const double ds = seg.length_m / n;
      for (int i = 0; i < n; ++i) {
        p.x_m += ds * std::cos(p.theta_rad);
        p.y_m += ds * std::sin(p.theta_rad);
        points.push_back(p);
      }
    } else {
      const double turn = seg.turn_deg * std::numbers::pi / 180.0;
      const double length = std::abs(turn) * seg.radius_m;
      const int n = std::max(1, static_cast<int>(std::ceil(length / step_m)));
      const double dtheta = turn / n;
      const double chord = 2.0 * seg.radius_m * std::sin(std::abs(dtheta) / 2.0);
      for (int i = 0; i < n; ++i) {
        const double mid = p.theta_rad + dtheta / 2.0;
        p.x_m += chord * std::cos(mid);
        p.y_m += chord * std::sin(mid);
        p.theta_rad += dtheta;
        points.push_back(p);
      }
    }
  }
  return points;
}

double routeLength_m(const std::vector<RouteSegment>& route) {
  double total = 0.0;
  for (const RouteSegment& seg : route) {
    total += seg.turn_deg == 0.0 ? seg.length_m
                                 : std::abs(seg.turn_deg) * std::numbers::pi / 180.0 * seg.radius_m;
  }
  return total;
}

}  // namespace divsnav::sim
