// Closed-loop teach and replay in the simulated world: the robot must converge onto the taught
// path, and the same scenario must give the same numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "closed_loop_fixture.h"
#include "divsnav/core/units.h"
#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/scenario.h"
#include "scratch_dir.h"

namespace divsnav::sim {
namespace {

using core::kDegPerRad;

struct Outcome {
  RunMetrics metrics;
  std::size_t rows = 0;
  msg::Pose2 end;
  int estimates = 0;
};

// 320 × 240 keeps each case within a few seconds of rendering even under a parallel ctest.
constexpr const char* kSmallCamera = "[camera]\nwidth = 320\nheight = 240\n";

Outcome run(const std::string& text) {
  const test::Traversal t = test::teachAndReplay(kSmallCamera + text);
  if (!t.replay) {
    return {};
  }
  Outcome out;
  out.metrics = t.metrics;
  out.rows = t.replay->rows.size();
  out.end = t.replay->rows.back().truth;
  out.estimates = static_cast<int>(t.replay->estimates.size());
  return out;
}

std::string corridor(const std::string& replay, const std::string& mode) {
  return "[world]\npreset = \"corridor\"\n[replay]\n" + replay + "\n[control]\nmode = \"" + mode +
         "\"\n";
}

TEST(ClosedLoop, SameScenarioSameNumbers) {
  // GIVEN a short corridor run with slip and lighting changes (everything seeded)
  const std::string text =
      "[route]\nlength_m = 5\n[robot]\nslip_sigma = 0.01\n"
      "[replay]\ninitial_heading_offset_deg = 4\nlighting_gain = 0.8\nnoise_sigma = 2\n"
      "[control]\nmode = \"continuous\"\n";
  // WHEN it runs twice THEN every number is identical
  const Outcome a = run(text);
  const Outcome b = run(text);
  ASSERT_GT(a.rows, 100u);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.estimates, b.estimates);
  EXPECT_EQ(a.metrics.final_lateral_error_m, b.metrics.final_lateral_error_m);
  EXPECT_EQ(a.metrics.final_heading_error_deg, b.metrics.final_heading_error_deg);
  EXPECT_EQ(a.metrics.mean_abs_lateral_error_m, b.metrics.mean_abs_lateral_error_m);
  EXPECT_EQ(a.end.x_m, b.end.x_m);
  EXPECT_EQ(a.end.theta_rad, b.end.theta_rad);
}

TEST(ClosedLoop, OpenLoopKeepsTheInitialTurn) {
  // GIVEN a replay started 5° to the left and no correction
  const Outcome o = run(corridor("initial_heading_offset_deg = 5", "open_loop"));
  // THEN it ends 10 m · sin 5° ≈ 0.87 m to the left, still turned 5°
  EXPECT_TRUE(o.metrics.completed);
  EXPECT_NEAR(o.metrics.final_lateral_error_m, 0.87, 0.05);
  EXPECT_NEAR(o.metrics.final_heading_error_deg, 5.0, 0.3);
  EXPECT_NEAR(o.metrics.route_length_m, 10.0, 0.05);
}

TEST(ClosedLoop, PaperModeCorrectsALeftTurn) {
  // GIVEN a replay started 5° to the left, the paper's manoeuvre
  const Outcome o = run(corridor("initial_heading_offset_deg = 5", "paper"));
  // THEN it ends on the path: |lateral| ≤ 0.10 m, |heading| ≤ 2°
  EXPECT_TRUE(o.metrics.completed);
  EXPECT_LE(std::abs(o.metrics.final_lateral_error_m), 0.10);
  EXPECT_LE(std::abs(o.metrics.final_heading_error_deg), 2.0);
  EXPECT_GE(o.metrics.maneuvers, 1);
}

TEST(ClosedLoop, PaperModeIsUntouchedByTheDriftFilter) {
  // GIVEN the paper's manoeuvre on a heading offset and on a lateral offset, with continuous
  // mode's drift filter switched on and off
  for (const char* offset : {"initial_heading_offset_deg = 5", "initial_lateral_offset_m = 0.25"}) {
    const Outcome on = run(corridor(offset, "paper") + "drift_filter = true\n");
    const Outcome off = run(corridor(offset, "paper") + "drift_filter = false\n");
    // THEN paper mode drives exactly the same: the filter belongs to continuous mode only
    ASSERT_GT(on.rows, 100u) << offset;
    EXPECT_EQ(on.rows, off.rows) << offset;
    EXPECT_EQ(on.estimates, off.estimates) << offset;
    EXPECT_EQ(on.metrics.maneuvers, off.metrics.maneuvers) << offset;
    EXPECT_EQ(on.metrics.final_lateral_error_m, off.metrics.final_lateral_error_m) << offset;
    EXPECT_EQ(on.metrics.final_heading_error_deg, off.metrics.final_heading_error_deg) << offset;
    EXPECT_EQ(on.end.x_m, off.end.x_m) << offset;
    EXPECT_EQ(on.end.theta_rad, off.end.theta_rad) << offset;
  }
}

TEST(ClosedLoop, ContinuousModeCorrectsARightTurn) {
  // GIVEN a replay started 5° to the right, continuous correction
  const Outcome o = run(corridor("initial_heading_offset_deg = -5", "continuous"));
  // THEN it ends on the path without a single manoeuvre
  EXPECT_TRUE(o.metrics.completed);
  EXPECT_LE(std::abs(o.metrics.final_lateral_error_m), 0.10);
  EXPECT_LE(std::abs(o.metrics.final_heading_error_deg), 2.0);
  EXPECT_LE(o.metrics.max_lateral_error_m, 0.15);
  EXPECT_EQ(o.metrics.maneuvers, 0);
}

TEST(ClosedLoop, ContinuousModeHalvesALateralOffsetInTheCorridor) {
  // GIVEN a replay started 0.25 m to the left, parallel to the path
  const Outcome o = run(corridor("initial_lateral_offset_m = 0.25", "continuous"));
  // THEN the offset is at least halved by the end
  EXPECT_TRUE(o.metrics.completed);
  EXPECT_NEAR(o.metrics.initial_lateral_error_m, 0.25, 0.01);
  EXPECT_LE(std::abs(o.metrics.final_lateral_error_m), 0.125);
}

TEST(ClosedLoop, TheDriftFilterBringsIssue13sSeed3CorridorCaseOntoThePath) {
  // GIVEN issue 13's failing case at the full 640 × 480: world seed 3, corridor, replay started
  // 0.25 m right (the gated blend ended 0.77 m off: wrong-signed first shifts, floor overruled)
  const test::Traversal t = test::teachAndReplay(
      "[world]\npreset = \"corridor\"\nseed = 3\n[replay]\ninitial_lateral_offset_m = -0.25\n"
      "[control]\nmode = \"continuous\"\n");
  ASSERT_TRUE(t.replay.has_value());
  // THEN with the drift filter it ends within the issue's nominal target: 0.05 m and 1°
  EXPECT_TRUE(t.metrics.completed);
  EXPECT_LE(std::abs(t.metrics.final_lateral_error_m), 0.05);
  EXPECT_LE(std::abs(t.metrics.final_heading_error_deg), 1.0);
  // AND the floor's readings steered: most were accepted, and the filter's y tracked the truth
  int ground_accepted = 0;
  int ground_offered = 0;
  double worst_late_error_m = 0.0;
  for (const EstimateRow& row : t.replay->estimates) {
    if (row.filter.ground != msg::FilterVerdict::kNone) {
      ++ground_offered;
      ground_accepted += row.filter.ground == msg::FilterVerdict::kAccepted ? 1 : 0;
    }
    // From 5 m on: with the odometry's drift rate as a third unknown the filter finds y later
    // here (worst |y − truth| after 3 m: 0.142 m, after 4 m 0.081, after 5 m 0.059; 0.048
    // after 3 m without that state), while the case still ends on the path.
    if (row.estimate.distance_m > 5.0) {
      worst_late_error_m =
          std::max(worst_late_error_m, std::abs(row.filter.lateral_m - row.true_lateral_m));
    }
  }
  EXPECT_GT(ground_offered, 50);
  EXPECT_GT(ground_accepted, ground_offered / 2);
  EXPECT_LT(worst_late_error_m, 0.08);
}

TEST(ClosedLoop, TheStartChecksHeadingBringsIssue13sCarParkStartsOntoThePath) {
  // GIVEN issue 13's two nominal misses of the drift filter at the full 640 × 480: the car park,
  // world seed 2 started 10° right and seed 7 started 10° left. Started at ψ = 0 (σ ~11°), the
  // filter took the first floor readings from wrong peaks (L beyond 0.5 m out) and ended 1.7 m
  // and 2.7 m off.
  struct Case {
    int seed;
    double heading_deg;
  };
  for (const Case c : {Case{2, -10.0}, Case{7, 10.0}}) {
    SCOPED_TRACE("seed " + std::to_string(c.seed));
    const test::Traversal t = test::teachAndReplay(
        "[world]\npreset = \"parking\"\nseed = " + std::to_string(c.seed) +
        "\n[replay]\ninitial_heading_offset_deg = " + std::to_string(c.heading_deg) +
        "\n[control]\nmode = \"continuous\"\n");
    ASSERT_TRUE(t.replay.has_value());
    const auto first_estimate = std::find_if(
        t.replay->estimates.begin(), t.replay->estimates.end(),
        [](const EstimateRow& r) { return r.estimate.status == msg::EstimateStatus::kEstimate; });
    ASSERT_NE(first_estimate, t.replay->estimates.end());
    // THEN the start check's heading is the filter's first reading: the robot turns back to the
    // taught heading during the blind start (without it, still 10° off at the first estimate,
    // 0.5 m on), and the filter's heading then is the true one within 2°
    const EstimateRow& first = *first_estimate;
    EXPECT_LT(std::abs(first.true_heading_deg), 3.0);
    EXPECT_NEAR(first.filter.heading_rad * kDegPerRad, first.true_heading_deg, 2.0);
    // AND the replay ends within the issue's nominal target: 0.05 m and 1°
    EXPECT_TRUE(t.metrics.completed);
    EXPECT_LE(std::abs(t.metrics.final_lateral_error_m), 0.05);
    EXPECT_LE(std::abs(t.metrics.final_heading_error_deg), 1.0);
  }
}

TEST(ClosedLoop, TheFloorHalvesALateralOffsetOutdoors) {
  // GIVEN a replay started 0.25 m to the right in the parking lot, where distant scenery moves
  // by under one change-vector column for such an offset (the paper's Fig. 11)
  const std::string scenario =
      "[world]\npreset = \"parking\"\n[replay]\ninitial_lateral_offset_m = -0.25\n"
      "wheel_radius_error = 0.01\n[control]\nmode = \"continuous\"\n";
  // WHEN continuous mode replays it with the floor's look-ahead offset (the default)
  const Outcome with_floor = run(scenario);
  // THEN the offset is at least halved
  EXPECT_TRUE(with_floor.metrics.completed);
  EXPECT_LE(std::abs(with_floor.metrics.final_lateral_error_m), 0.125);
  // AND without the floor (ground_weight = 0) the change vectors alone do not get there
  const Outcome without_floor = run(scenario + "ground_weight = 0\n");
  EXPECT_GT(std::abs(without_floor.metrics.final_lateral_error_m), 0.125);
}

// A run's estimates and how far each one's teach vector is, along the route, from the robot.
struct Pairing {
  RunMetrics metrics;
  std::size_t estimates = 0;
  double max_pairing_gap_m = 0.0;  // |teach vector distance − replay distance|, over estimates
  double last_teach_distance_m = 0.0;
};

Pairing pairing(const std::string& text) {
  const test::Traversal t = test::teachAndReplay(kSmallCamera + text);
  Pairing out;
  if (!t.replay) {
    return out;
  }
  const auto& teach = t.teach;
  const auto& replay = t.replay;
  out.metrics = t.metrics;
  const auto distances = teach->route.vectorDistance_m();
  for (const EstimateRow& row : replay->estimates) {
    const double taught = distances[row.estimate.teach_index];
    out.max_pairing_gap_m =
        std::max(out.max_pairing_gap_m, std::abs(taught - row.estimate.distance_m));
    out.last_teach_distance_m = taught;
    ++out.estimates;
  }
  return out;
}

TEST(ClosedLoop, EveryCorrespondenceModeTracksTheRouteAndCorrectsAHeadingError) {
  for (const std::string mode : {"paper", "continuous"}) {
    for (const std::string correspondence : {"distance", "time", "index", "visual"}) {
      // GIVEN a replay started 5° to the left, paired with the teach by this correspondence
      const Pairing p = pairing(
          "[world]\npreset = \"corridor\"\n[replay]\n"
          "initial_heading_offset_deg = 5\n[control]\nmode = \"" +
          mode + "\"\n[divs]\ncorrespondence = \"" + correspondence + "\"\n");
      const std::string what = mode + ", " + correspondence;
      // THEN it ends on the path: |lateral| ≤ 0.10 m, |heading| ≤ 2°
      EXPECT_TRUE(p.metrics.completed) << what;
      EXPECT_LE(std::abs(p.metrics.final_lateral_error_m), 0.10) << what;
      EXPECT_LE(std::abs(p.metrics.final_heading_error_deg), 2.0) << what;
      // AND its teach position advanced as the distance does: every estimate paired with a
      // teach vector within 0.15 m of the robot's travelled distance (visual: within its
      // search window of ±10 vectors around that, ≈ 0.2 m at 2 cm per selected frame, plus
      // one), the last near the end
      ASSERT_GT(p.estimates, 5u) << what;
      EXPECT_LE(p.max_pairing_gap_m, correspondence == "visual" ? 0.25 : 0.15) << what;
      EXPECT_GT(p.last_teach_distance_m, 0.9 * p.metrics.route_length_m) << what;
    }
  }
}

TEST(ClosedLoop, AFrozenOrBlankCameraNeverSteersTheRobot) {
  for (const std::string mode : {"paper", "continuous"}) {
    for (const std::string fault : {"frozen", "blank"}) {
      // GIVEN a corridor replay started on the path whose camera freezes (the last frame again
      // and again) or goes black after 3 m
      const test::Traversal t = test::teachAndReplay(
          std::string(kSmallCamera) +
          "[world]\npreset = \"corridor\"\n[replay]\ncamera_fault = \"" + fault +
          "\"\ncamera_fault_after_m = 3\n[control]\nmode = \"" + mode + "\"\n");
      ASSERT_TRUE(t.replay.has_value());
      const auto& replay = t.replay;
      const RunMetrics& m = t.metrics;
      const std::string what = mode + ", " + fault;
      // THEN no estimate comes after the fault's onset (a stale or flat view is no estimate;
      // the old argmax of an all-zero S was a full-scale s = −49) and the robot keeps the
      // path: it is never steered by what it no longer sees
      int after = 0;
      for (const EstimateRow& row : replay->estimates) {
        after += row.estimate.distance_m > 3.02 ? 1 : 0;
      }
      EXPECT_EQ(after, 0) << what;
      EXPECT_TRUE(m.completed) << what;
      EXPECT_LE(std::abs(m.final_lateral_error_m), 0.05) << what;
      EXPECT_LE(std::abs(m.final_heading_error_deg), 1.0) << what;
      // AND the replay raises its low-confidence fault 1.5 m into the fault
      EXPECT_GE(replay->low_confidence_at_m, 3.0 + 1.4) << what;
      EXPECT_LE(replay->low_confidence_at_m, 3.0 + 1.7) << what;
    }
  }
}

TEST(ClosedLoop, CurvedRouteIsFollowedWithPausesInTheTurn) {
  // GIVEN a route with a 90° left turn and a replay started 3° to the left
  const Outcome o =
      run("[route]\nsegments = [ { length_m = 4.0 }, { turn_deg = 90.0, radius_m = 2.0 }, "
          "{ length_m = 3.0 } ]\n[replay]\ninitial_heading_offset_deg = 3\n[control]\n"
          "mode = \"continuous\"\n");
  // THEN it completes on the path (open loop would end ≈ 0.3 m off: the 3° kept over 7 m)
  EXPECT_TRUE(o.metrics.completed);
  EXPECT_NEAR(o.metrics.route_length_m, 4.0 + 3.0 + std::acos(-1.0), 0.05);
  EXPECT_LE(std::abs(o.metrics.final_lateral_error_m), 0.10);
  EXPECT_LE(std::abs(o.metrics.final_heading_error_deg), 2.0);
}

}  // namespace
}  // namespace divsnav::sim

namespace divsnav::sim {
namespace {

TEST(ClosedLoop, SavedFramesAreASequenceFolder) {
  // GIVEN a short teach with frame saving into a fresh folder
  std::string error;
  const auto scenario = parseScenario(
      "[camera]\nwidth = 160\nheight = 120\n[route]\nlength_m = 1.0\n", "t.toml", &error);
  ASSERT_TRUE(scenario.has_value()) << error;
  const auto world = ClosedLoop::makeWorld(*scenario, &error);
  ASSERT_TRUE(world.has_value()) << error;
  // (A folder that does not exist yet: saving makes it.)
  const divsnav::test::ScratchDir scratch("divsnav-frames");
  const std::filesystem::path dir = scratch / "frames";
  TraversalOptions options;
  options.save_frames_dir = dir.string();
  const auto teach = ClosedLoop::teach(*scenario, *world, options, &error);
  ASSERT_TRUE(teach.has_value()) << error;
  // THEN it holds one PNG per selected frame and odometry.csv in the DESIGN.md §4 format
  std::ifstream csv(dir / "odometry.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line, "frame,t,distance,x,y,theta");
  std::size_t rows = 0;
  double last_distance = -1.0;
  while (std::getline(csv, line)) {
    const std::string name = line.substr(0, line.find(','));
    EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
    const double distance = std::stod(line.substr(line.find(',', line.find(',') + 1) + 1));
    EXPECT_GE(distance, last_distance);  // distance never decreases
    last_distance = distance;
    ++rows;
  }
  EXPECT_EQ(rows, teach->selected_frames);
  EXPECT_EQ(rows, teach->route.profileSize());
  EXPECT_NEAR(last_distance, 1.0, 0.05);
}

}  // namespace
}  // namespace divsnav::sim
