// Closed-loop teach and replay with a camera pitched down and mounted ahead of the robot's
// turning centre: the floor must read the sideways offset in that geometry and bring the robot
// back onto the taught path.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "closed_loop_fixture.h"
#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/scenario.h"

namespace divsnav::sim {
namespace {

// 320 × 240 keeps each case within a few seconds of rendering even under a parallel ctest.
constexpr const char* kPitchedCamera =
    "[camera]\nwidth = 320\nheight = 240\npitch_deg = 10\nforward_offset_m = 0.15\n";

RunMetrics run(const std::string& text) {
  return test::teachAndReplay(kPitchedCamera + text).metrics;
}

TEST(ClosedLoopPitch, TheScenarioCameraIsTheFloorsCamera) {
  // GIVEN a scenario whose camera is pitched and mounted ahead of the robot centre
  std::string error;
  const auto scenario = parseScenario(kPitchedCamera, "test.toml", &error);
  ASSERT_TRUE(scenario.has_value()) << error;
  // THEN the navigation's floor geometry is that camera's
  EXPECT_DOUBLE_EQ(scenario->nav.ground.camera_pitch_deg, 10.0);
  EXPECT_DOUBLE_EQ(scenario->nav.ground.camera_forward_m, 0.15);
  EXPECT_DOUBLE_EQ(scenario->nav.ground.camera_height_m, scenario->camera.mount_height_m);
  // AND a [control] table cannot contradict it
  EXPECT_FALSE(parseScenario("[control]\ncamera_forward = 0.3\n", "test.toml", &error));
  EXPECT_NE(error.find("camera_forward comes from the [camera] table"), std::string::npos);
}

TEST(ClosedLoopPitch, TheFloorBringsBackALateralOffsetInTheCorridor) {
  // GIVEN a replay started 0.25 m to the left in the corridor, parallel to the path
  const RunMetrics m =
      run("[world]\npreset = \"corridor\"\n[replay]\ninitial_lateral_offset_m = 0.25\n[control]\n"
          "mode = \"continuous\"\n");
  // WHEN continuous mode steers by the floor's look-ahead offset THEN it ends near the path
  // without overshooting it on the way
  EXPECT_TRUE(m.completed);
  EXPECT_NEAR(m.initial_lateral_error_m, 0.25, 0.01);
  EXPECT_LE(std::abs(m.final_lateral_error_m), 0.08);
  EXPECT_LE(std::abs(m.final_heading_error_deg), 2.0);
  EXPECT_LE(m.max_lateral_error_m, 0.3);
}

}  // namespace
}  // namespace divsnav::sim
