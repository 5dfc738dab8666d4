// Scenario files: every key lands where it should, every mistake is one line with file:line.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <tuple>

#include "divsnav/sim/scenario.h"
#include "divsnav/sim/sweep_conditions.h"

namespace divsnav::sim {
namespace {

std::string parseError(const std::string& text) {
  std::string error;
  const auto scenario = parseScenario(text, "s.toml", &error);
  EXPECT_FALSE(scenario.has_value()) << text;
  return error;
}

TEST(Scenario, ReadsEveryTable) {
  // GIVEN a scenario that sets keys of every table
  const std::string text = R"(
name = "x"
[world]
preset = "parking"
seed = 9
texture_dir = "/tmp/photos"
[camera]
width = 320
height = 240
fps = 20
[route]
length_m = 6.5
[robot]
slip_sigma = 0.01
[teach]
speed_mps = 0.25
initial_turn_deg = -5
[replay]
initial_heading_offset_deg = 10
initial_lateral_offset_m = -0.25
wheel_radius_error = 0.02
lighting_gain = 0.7
lighting_gamma = 1.3
moving_objects = 3
removed_objects_fraction = 0.2
[control]
mode = "continuous"
heading_gain = 1.5
[divs]
w = 20
d = 40
selection = "argmax"
)";
  std::string error;
  const auto s = parseScenario(text, "s.toml", &error);
  ASSERT_TRUE(s.has_value()) << error;
  // THEN every value is where it belongs
  EXPECT_EQ(s->name, "x");
  EXPECT_EQ(s->world.preset, WorldPreset::kParking);
  EXPECT_EQ(s->world.seed, 9u);
  EXPECT_EQ(s->world.texture_dir, "/tmp/photos");
  EXPECT_EQ(s->camera.width, 320);
  EXPECT_DOUBLE_EQ(s->camera_fps, 20.0);
  EXPECT_NEAR(routeLength_m(s->route), 6.5, 1e-12);
  EXPECT_DOUBLE_EQ(s->robot.slip_sigma, 0.01);
  EXPECT_DOUBLE_EQ(s->teach_speed_mps, 0.25);
  EXPECT_DOUBLE_EQ(s->teach_initial_turn_deg, -5.0);
  EXPECT_DOUBLE_EQ(s->replay_heading_offset_deg, 10.0);
  EXPECT_DOUBLE_EQ(s->replay_lateral_offset_m, -0.25);
  EXPECT_DOUBLE_EQ(s->replay_wheel_radius_error, 0.02);
  EXPECT_DOUBLE_EQ(s->replay_conditions.illumination_gain, 0.7);
  EXPECT_DOUBLE_EQ(s->replay_conditions.gamma, 1.3);
  EXPECT_EQ(s->replay_conditions.moving_objects, 3);
  EXPECT_DOUBLE_EQ(s->replay_conditions.removed_objects_fraction, 0.2);
  EXPECT_EQ(s->nav.mode, nav::ControlMode::kContinuous);
  EXPECT_DOUBLE_EQ(s->nav.heading_gain_per_s, 1.5);
  EXPECT_EQ(s->divs.window_frames, 20);
  EXPECT_EQ(s->divs.bins, 40);
  EXPECT_EQ(s->divs.selection, core::ShiftSelection::kArgmax);
  // AND the world route is the route's polyline
  ASSERT_GE(s->world.route.size(), 2u);
  EXPECT_NEAR(s->world.route.back().x_m, 6.5, 1e-9);
}

TEST(Scenario, DefaultsAreThePapersSetting) {
  // GIVEN an empty file THEN a 10 m straight corridor at 0.3 m/s, paper mode, w/d/e 25/50/5
  std::string error;
  const auto s = parseScenario("", "empty.toml", &error);
  ASSERT_TRUE(s.has_value()) << error;
  EXPECT_EQ(s->world.preset, WorldPreset::kCorridor);
  EXPECT_NEAR(routeLength_m(s->route), 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(s->teach_speed_mps, 0.3);
  EXPECT_EQ(s->nav.mode, nav::ControlMode::kPaper);
  EXPECT_EQ(s->divs.window_frames, 25);
  EXPECT_EQ(s->divs.bins, 50);
  EXPECT_EQ(s->divs.correlation_window, 5);
}

TEST(Scenario, UnknownKeysNameTheirLine) {
  // GIVEN a misspelt key on line 4 THEN the error names the file, the line and the key
  EXPECT_EQ(parseError("[world]\npreset = \"corridor\"\n[replay]\ninitial_heading_ofset_deg = 2\n"),
            "s.toml:4: unknown key replay.initial_heading_ofset_deg");
  EXPECT_EQ(parseError("\n[wrold]\nseed = 1\n"), "s.toml:2: unknown table [wrold]");
  EXPECT_EQ(parseError("[divs]\nw = 25\nwindow = 3\n"), "s.toml:3: unknown key divs.window");
}

TEST(Scenario, BadValuesNameTheirLine) {
  EXPECT_EQ(parseError("[world]\n\npreset = \"moon\"\n"),
            "s.toml:3: world.preset must be corridor, entrance or parking");
  EXPECT_EQ(parseError("[teach]\nspeed_mps = \"fast\"\n"),
            "s.toml:2: teach.speed_mps must be a number");
  EXPECT_EQ(parseError("[divs]\nw = 0\n"), "s.toml:2: divs.w = 0 is outside [1, 255]");
  EXPECT_EQ(parseError("[divs]\nw = 2.5\n"), "s.toml:2: divs.w must be an integer");
  EXPECT_EQ(parseError("[control]\nmode = \"magic\"\n"),
            "s.toml:2: control.mode must be open_loop, paper or continuous");
  EXPECT_EQ(parseError("[divs]\nselection = \"best\"\n"),
            "s.toml:2: divs.selection must be hill_climb or argmax");
  EXPECT_EQ(parseError("[replay]\nmoving_objects = 65\n"),
            "s.toml:2: replay.moving_objects = 65 is outside [0, 64]");
  EXPECT_EQ(parseError("[replay]\n\ncamera_fault = \"dusty\"\n"),
            "s.toml:3: replay.camera_fault must be \"none\", \"frozen\" or \"blank\"");
  EXPECT_EQ(parseError("[replay]\ncamera_fault = 1\n"),
            "s.toml:2: replay.camera_fault must be \"none\", \"frozen\" or \"blank\"");
}

TEST(Scenario, RouteMistakesAreCaught) {
  EXPECT_EQ(parseError("[route]\nlength_m = 5\nsegments = [ { length_m = 2 } ]\n"),
            "s.toml:1: route: give either length_m or segments, not both");
  EXPECT_EQ(parseError("[route]\nsegments = [ { turn_deg = 90 } ]\n"),
            "s.toml:2: route.segments[]: an arc needs radius_m > 0");
  EXPECT_EQ(parseError("[route]\nsegments = []\n"),
            "s.toml:2: route.segments must be a non-empty array of tables");
}

TEST(Scenario, SyntaxErrorsNameTheirLine) {
  const std::string error = parseError("[world]\nseed = 1\npreset = \n");
  EXPECT_EQ(error.rfind("s.toml:3: ", 0), 0u) << error;
}

TEST(Scenario, MissingFileIsOneLine) {
  std::string error;
  EXPECT_FALSE(loadScenario("/nonexistent/x.toml", &error).has_value());
  EXPECT_EQ(error, "/nonexistent/x.toml: cannot open the scenario file");
}

TEST(Route, SegmentsBuildTheRightPolyline) {
  // GIVEN 5 m straight, a 90° left arc of radius 1 m, 2 m straight
  const std::vector<RouteSegment> route = {{5.0, 0.0, 0.0}, {0.0, 90.0, 1.0}, {2.0, 0.0, 0.0}};
  // THEN the length is 5 + π/2 + 2 and the end is at (6, 3) heading +y
  EXPECT_NEAR(routeLength_m(route), 7.0 + std::numbers::pi / 2.0, 1e-12);
  const std::vector<msg::Pose2> points = routePolyline(route, 0.05);
  EXPECT_NEAR(points.back().x_m, 6.0, 1e-9);
  EXPECT_NEAR(points.back().y_m, 3.0, 1e-9);
  EXPECT_NEAR(points.back().theta_rad, std::numbers::pi / 2.0, 1e-9);
}

}  // namespace
}  // namespace divsnav::sim

namespace divsnav::sim {
namespace {

TEST(Scenario, ShippedScenariosParse) {
  // GIVEN every scenario under config/scenarios THEN each parses without an error
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(DIVSNAV_SCENARIO_DIR)) {
    if (entry.path().extension() != ".toml") {
      continue;
    }
    std::string error;
    EXPECT_TRUE(loadScenario(entry.path().string(), &error).has_value()) << error;
    ++count;
  }
  EXPECT_GE(count, 1);
}

}  // namespace
}  // namespace divsnav::sim

namespace divsnav::sim {
namespace {

// The replay fields a sweep condition may change, as one comparable tuple.
auto replayFields(const Scenario& s) {
  const Conditions& c = s.replay_conditions;
  return std::make_tuple(c.illumination_gain, c.gamma, c.moving_objects, c.removed_objects_fraction,
                         c.noise_sigma, s.replay_wheel_radius_error,
                         s.replay_wheel_radius_difference);
}

TEST(SweepConditions, EachNamedConditionChangesWhatIssue13Lists) {
  // GIVEN the default scenario
  std::string error;
  const std::optional<Scenario> base = parseScenario("", "<defaults>", &error);
  ASSERT_TRUE(base.has_value()) << error;
  // THEN every listed condition exists with its targets and sets exactly its knobs of the replay
  struct Expected {
    const char* name;
    std::tuple<double, double, int, double, double, double, double> fields;
    double lateral_m;
    double heading_deg;
  };
  const Expected expected[] = {
      {"nominal", {1.0, 1.0, 0, 0.0, 0.0, 0.0, 0.0}, 0.05, 1.0},
      {"dim", {0.5, 0.7, 0, 0.0, 0.0, 0.0, 0.0}, 0.10, 2.0},
      {"bright", {2.0, 1.4, 0, 0.0, 0.0, 0.0, 0.0}, 0.10, 2.0},
      {"moving", {1.0, 1.0, 3, 0.0, 0.0, 0.0, 0.0}, 0.10, 2.0},
      {"removed", {1.0, 1.0, 0, 0.2, 0.0, 0.0, 0.0}, 0.10, 2.0},
      {"wheel_radius", {1.0, 1.0, 0, 0.0, 0.0, 0.02, 0.0}, 0.10, 2.0},
      {"wheel_difference", {1.0, 1.0, 0, 0.0, 0.0, 0.0, 0.01}, 0.10, 2.0},
      {"noise", {1.0, 1.0, 0, 0.0, 4.0, 0.0, 0.0}, 0.10, 2.0},
  };
  ASSERT_EQ(replayFields(*base), expected[0].fields);
  ASSERT_EQ(sweepConditions().size(), std::size(expected));
  for (const Expected& e : expected) {
    const SweepCondition* condition = findSweepCondition(e.name);
    ASSERT_NE(condition, nullptr) << e.name;
    EXPECT_DOUBLE_EQ(condition->target_lateral_m, e.lateral_m) << e.name;
    EXPECT_DOUBLE_EQ(condition->target_heading_deg, e.heading_deg) << e.name;
    Scenario s = *base;
    applySweepCondition(*condition, s);
    EXPECT_EQ(replayFields(s), e.fields) << e.name;
    // the teach is never changed, and the result is a valid replay
    EXPECT_EQ(s.teach_conditions.illumination_gain, base->teach_conditions.illumination_gain);
    EXPECT_EQ(s.teach_conditions.moving_objects, base->teach_conditions.moving_objects);
    EXPECT_FALSE(s.replay_conditions.validate().has_value()) << e.name;
  }
}

TEST(SweepConditions, UnknownNameIsNotFound) {
  EXPECT_EQ(findSweepCondition("foggy"), nullptr);
  EXPECT_EQ(findSweepCondition(""), nullptr);
  EXPECT_EQ(findSweepCondition("Nominal"), nullptr);
}

}  // namespace
}  // namespace divsnav::sim
