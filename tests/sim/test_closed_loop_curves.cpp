// Replay accuracy beyond the paper (issue 13): routes with bends and one that crosses itself,
// followed within 0.10 m everywhere, estimation paused in the bends and resumed after them;
// visual correspondence ending a replay with 5 % larger wheels where the teach ended.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "divsnav/core/params.h"
#include "divsnav/nav/route.h"
#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/scenario.h"

namespace divsnav::sim {
namespace {

struct Replayed {
  std::optional<TeachResult> teach;
  std::optional<ReplayResult> replay;
  RunMetrics metrics;
};

/// Teaches and replays config/scenarios/NAME.toml, after \a change (if any) on the scenario.
template <typename Change>
Replayed runScenario(const std::string& name, Change&& change) {
  Replayed out;
  std::string error;
  std::optional<Scenario> s =
      loadScenario(std::string(DIVSNAV_SCENARIO_DIR) + "/" + name + ".toml", &error);
  EXPECT_TRUE(s.has_value()) << error;
  if (!s) {
    return out;
  }
  change(*s);
  const std::optional<World> world = ClosedLoop::makeWorld(*s, &error);
  EXPECT_TRUE(world.has_value()) << error;
  if (!world) {
    return out;
  }
  TraversalOptions options;
  options.keep_shift_vectors = false;
  out.teach = ClosedLoop::teach(*s, *world, options, &error);
  EXPECT_TRUE(out.teach.has_value()) << error;
  if (out.teach) {
    out.replay = ClosedLoop::replay(*s, *world, *out.teach, options, &error);
    EXPECT_TRUE(out.replay.has_value()) << error;
  }
  if (out.replay) {
    out.metrics = ClosedLoop::metrics(*out.teach, *out.replay);
  }
  return out;
}

Replayed runScenario(const std::string& name) {
  return runScenario(name, [](Scenario&) {});
}

/// The largest distance between an estimate's teach vector and the robot's travelled distance
/// over the estimates of \a r: small when the pairing follows the route through bends.
double worstPairingGap_m(const Replayed& r) {
  const auto vector_distance = r.teach->route.vectorDistance_m();
  double worst_m = 0.0;
  for (const EstimateRow& row : r.replay->estimates) {
    EXPECT_LT(row.estimate.teach_index, vector_distance.size());
    if (row.estimate.teach_index < vector_distance.size()) {
      worst_m = std::max(
          worst_m, std::abs(vector_distance[row.estimate.teach_index] - row.estimate.distance_m));
    }
  }
  return worst_m;
}

void expectFollowedEverywhereWithin(const std::string& name, double max_lateral_m) {
  // GIVEN the scenario (a route with bends, replayed 3° off with a 0.5 % larger right wheel)
  const Replayed r = runScenario(name);
  ASSERT_TRUE(r.replay.has_value()) << name;
  // THEN the replay reaches the route's end and is never more than max_lateral_m off the
  // taught path, at any control tick (not only at its end)
  EXPECT_TRUE(r.metrics.completed) << name;
  EXPECT_LE(r.metrics.max_lateral_error_m, max_lateral_m) << name;
  EXPECT_LE(std::abs(r.metrics.final_heading_error_deg), 2.0) << name;
  // AND every estimate paired with a teach vector near the travelled distance (none with the
  // stretch before a bend the teach paused in)
  EXPECT_GT(r.metrics.estimates, 100) << name;
  EXPECT_LE(worstPairingGap_m(r), 0.15) << name;
}

TEST(ClosedLoopCurves, TheCurvedCorridorStaysWithinTenCentimetresEverywhere) {
  expectFollowedEverywhereWithin("curved_corridor", 0.10);  // seeds 1–8: 0.014 … 0.025
}

// The car-park S: seeds 1–8 give 0.020 … 0.029 m (0.022 … 0.067 before the filter weighed
// successive readings as what they hold; earlier 0.034 … 0.119, seed 6 entering the blind
// second bend 2.5° off in heading: the outdoor shift's error). 0.082 … 0.162 before the filter
// learnt the odometry's heading-drift rate (in the blind second bend the wheel difference
// turns the robot 0.7°/m unseen); 0.39 m at seed 1 before the replay waited where the teach
// paused.
TEST(ClosedLoopCurves, TheParkingSCurveStaysWithinTenCentimetresEverywhere) {
  expectFollowedEverywhereWithin("parking_s_curve", 0.10);
}

// The self-crossing loop: seeds 1–8 give 0.021 … 0.033 m (0.032 … 0.054 before successive
// readings were weighed as what they hold, 0.092 … 0.190 before the drift
// filter carried the heading-drift rate learnt on the first straight through the blind 270°
// bend).
TEST(ClosedLoopCurves, TheSelfCrossingParkingLoopStaysWithinTenCentimetresEverywhere) {
  expectFollowedEverywhereWithin("parking_loop", 0.10);
}

TEST(ClosedLoopCurves, TheDriftRateLearntBeforeTheLoopCarriesItThroughItsBlindBend) {
  // GIVEN the self-crossing loop (5 m, a blind 270° bend, 5 m) with its 0.5 % larger right
  // wheel: the robot turns left (difference / track) per metre that odometry does not see
  const Replayed learnt = runScenario("parking_loop");
  const Replayed plain = runScenario("parking_loop", [](Scenario& s) {
    s.nav.filter_bias_std_deg_per_m = 0.0;  // the drift filter without the drift-rate state
    s.nav.filter_bias_process_deg_per_m = 0.0;
  });
  ASSERT_TRUE(learnt.replay.has_value());
  ASSERT_TRUE(plain.replay.has_value());
  std::string error;
  const std::optional<Scenario> s =
      loadScenario(std::string(DIVSNAV_SCENARIO_DIR) + "/parking_loop.toml", &error);
  ASSERT_TRUE(s.has_value()) << error;
  constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
  const double truth_deg_per_m =
      s->replay_wheel_radius_difference / s->robot.geometry.track_width_m * kDegPerRad;
  ASSERT_GT(truth_deg_per_m, 0.5);
  // WHEN it drives into the bend: the last estimate before the estimation pauses there
  const std::vector<EstimateRow>& rows = learnt.replay->estimates;
  std::size_t last_before_bend = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].estimate.distance_m - rows[i - 1].estimate.distance_m > 3.0) {
      last_before_bend = i - 1;
      break;
    }
  }
  ASSERT_GT(last_before_bend, 0U) << "no blind stretch found";
  // THEN the filter has learnt the drift rate from the first straight, within half of it
  const double bias_deg_per_m = rows[last_before_bend].filter.bias_rad_per_m * kDegPerRad;
  EXPECT_NEAR(bias_deg_per_m, truth_deg_per_m, 0.5 * truth_deg_per_m);
  EXPECT_GT(rows[last_before_bend].filter.bias_std_rad_per_m, 0.0);
  // AND carried through the bend it keeps the robot closer to the path than the filter
  // without it, within the 0.10 m everywhere
  EXPECT_TRUE(learnt.metrics.completed);
  EXPECT_LT(learnt.metrics.max_lateral_error_m, plain.metrics.max_lateral_error_m);
  EXPECT_LE(learnt.metrics.max_lateral_error_m, 0.10);
  // AND every reading's frames lay behind the robot, within a change image's few decimetres
  for (const EstimateRow& row : rows) {
    EXPECT_GE(row.estimate.distance_m - row.estimate.reference_distance_m, 0.0);
    EXPECT_LE(row.estimate.distance_m - row.estimate.reference_distance_m, 0.6);
  }
  // AND without the state the filter publishes none
  for (const EstimateRow& row : plain.replay->estimates) {
    ASSERT_EQ(row.filter.bias_rad_per_m, 0.0);
  }
}

TEST(ClosedLoopCurves, EstimationPausesInTheBendAndResumesAfterIt) {
  // GIVEN the curved corridor (4 m, a 90° left bend of 2 m radius, 3 m)
  const Replayed r = runScenario("curved_corridor");
  ASSERT_TRUE(r.replay.has_value());
  const nav::Route& route = r.teach->route;
  // The bend as the teach's profile has it: where the taught turn rate exceeds the pause rate.
  double bend_from_m = -1.0;
  double bend_to_m = -1.0;
  const nav::NavParams nav;
  for (std::size_t i = 0; i < route.profileSize(); ++i) {
    if (std::abs(route.command(i).angular_radps) > nav.pause_turn_rate_radps) {
      const double d = route.profileDistance_m()[i];
      bend_from_m = bend_from_m < 0.0 ? d : bend_from_m;
      bend_to_m = d;
    }
  }
  ASSERT_GT(bend_from_m, 3.5);
  ASSERT_GT(bend_to_m - bend_from_m, 2.5);  // most of the arc's π m
  // THEN no estimate comes from a frame taken in the bend, estimates come up to it, and again
  // within 0.8 m after it (the stream refills over w = 25 selected frames, ≈ 0.5 m)
  int in_bend = 0;
  double last_before_m = -1.0;
  double first_after_m = -1.0;
  for (const EstimateRow& row : r.replay->estimates) {
    const double d = row.estimate.distance_m;
    if (d > bend_from_m + 0.05 && d < bend_to_m - 0.05) {
      ++in_bend;
    }
    if (d <= bend_from_m) {
      last_before_m = d;
    }
    if (d >= bend_to_m && first_after_m < 0.0) {
      first_after_m = d;
    }
  }
  EXPECT_EQ(in_bend, 0);
  EXPECT_GT(last_before_m, bend_from_m - 0.3);
  ASSERT_GT(first_after_m, 0.0);
  EXPECT_LT(first_after_m, bend_to_m + 0.8);
  // AND after the bend the estimates pair with teach vectors from after it, as the travelled
  // distance does (the pairing is not left behind in the bend)
  const auto vector_distance = route.vectorDistance_m();
  for (const EstimateRow& row : r.replay->estimates) {
    if (row.estimate.distance_m >= bend_to_m) {
      ASSERT_LT(row.estimate.teach_index, vector_distance.size());
      EXPECT_NEAR(vector_distance[row.estimate.teach_index], row.estimate.distance_m, 0.15);
    }
  }
}

TEST(ClosedLoopCurves, EstimationWaitsWhereTheTeachPausedForABendTheReplayDoesNotPauseFor) {
  // GIVEN the car-park S whose second bend (2.5 m radius at 0.3 m/s: 0.12 rad/s) sits at the
  // pause threshold: the teach paused in it by its encoders, the replay's taught turn rate
  // stays just below it for much of the bend
  const Replayed r = runScenario("parking_s_curve");
  ASSERT_TRUE(r.replay.has_value());
  // THEN no estimate pairs with the last vector before the teach's pause, which lay up to
  // 1.3 m behind (the replay steered on those and ended 0.39 m off the path); every estimate
  // pairs within 0.15 m of the travelled distance
  EXPECT_LE(worstPairingGap_m(r), 0.15);
  EXPECT_LE(r.metrics.max_lateral_error_m, 0.15);
}

Replayed wheelErrorReplay(core::CorrespondenceMode correspondence) {
  return runScenario("corridor_wheel_error",
                     [&](Scenario& s) { s.divs.correspondence = correspondence; });
}

TEST(ClosedLoopCurves, VisualCorrespondenceEndsWhereTheTeachEndedDespiteLargerWheels) {
  // GIVEN a 10 m corridor replay whose wheels are 5 % larger than the nominal ones
  // WHEN it pairs by odometry distance THEN it stops ≈ 0.5 m beyond the taught end (its
  // odometry says 10 m when it has driven 10.5)
  const Replayed odometric = wheelErrorReplay(core::CorrespondenceMode::kDistance);
  ASSERT_TRUE(odometric.replay.has_value());
  EXPECT_TRUE(odometric.metrics.completed);
  EXPECT_GT(odometric.metrics.final_along_track_error_m, 0.40);
  // WHEN it pairs visually THEN it stops within 0.10 m of the taught end, on the path
  const Replayed visual = wheelErrorReplay(core::CorrespondenceMode::kVisual);
  ASSERT_TRUE(visual.replay.has_value());
  EXPECT_TRUE(visual.metrics.completed);
  EXPECT_LE(std::abs(visual.metrics.final_along_track_error_m), 0.10);
  EXPECT_LE(std::abs(visual.metrics.final_lateral_error_m), 0.05);
  // AND its visual pairing followed the route: the last estimate paired near the end
  ASSERT_FALSE(visual.replay->estimates.empty());
  const auto vector_distance = visual.teach->route.vectorDistance_m();
  EXPECT_GT(vector_distance[visual.replay->estimates.back().estimate.teach_index],
            visual.metrics.route_length_m - 0.3);
}

}  // namespace
}  // namespace divsnav::sim
