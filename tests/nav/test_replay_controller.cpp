#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "divsnav/core/shift_selector.h"
#include "divsnav/core/units.h"
#include "divsnav/nav/replay_controller.h"
#include "replay_fixture.h"

namespace divsnav::nav {
namespace {

using test::kColumnsPerBin;
using test::ReplayDriver;
using test::teachStraight;

constexpr double kDeg = core::kRadPerDeg;

core::DivsParams smallWindow() {
  core::DivsParams divs;
  divs.window_frames = 8;
  return divs;
}

double noTurn(double) {
  return 0.0;
}

TEST(ReplayController, RefusesRoutesItCannotReplay) {
  // GIVEN a configured controller
  ReplayController controller;
  ASSERT_FALSE(controller.configure(smallWindow(), NavParams{}, test::SyntheticSequence::kWidth,
                                    test::SyntheticSequence::kHeight));
  // WHEN started on nothing or on an empty route THEN it refuses and stays idle
  Route empty;
  EXPECT_FALSE(controller.start(nullptr, {}));
  EXPECT_FALSE(controller.start(&empty, {}));
  EXPECT_EQ(controller.state(), ReplayState::kIdle);
  EXPECT_DOUBLE_EQ(controller.command({}).linear_mps, 0.0);
}

TEST(ReplayController, PaperModeManoeuvresToTheRelativeGoalThenRefillsBlind) {
  // GIVEN a taught straight route and a replay whose content sits 3 bins to the right
  // (the robot is turned left: the clipped law says Δθ = 3°, Δy = 0.03 m)
  const core::DivsParams divs = smallWindow();
  NavParams nav;
  nav.mode = ControlMode::kPaper;
  const Route route = teachStraight(divs, nav, 300, noTurn);
  ASSERT_GT(route.vectorCount(), 100u);
  ReplayController controller;
  ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
  ReplayDriver driver(controller, 3 * kColumnsPerBin);

  // WHEN it drives until the first estimate
  ReplayFrameInfo info;
  int pushed = 0;
  for (int i = 0; i < 2000 && !info.estimate; ++i) {
    info = driver.tick();
    pushed += info.pushed ? 1 : 0;
  }
  // THEN the estimate comes with the w-th binary image, is +3 and starts a manoeuvre
  ASSERT_TRUE(info.estimate);
  EXPECT_EQ(pushed, divs.window_frames + 1);
  EXPECT_EQ(info.shift_columns, 3);
  EXPECT_NEAR(info.delta_theta_deg, 3.0, 1e-9);
  EXPECT_NEAR(info.delta_y_m, 0.03, 1e-9);
  EXPECT_TRUE(info.maneuver_started);
  EXPECT_EQ(controller.state(), ReplayState::kManeuver);
  const msg::Pose2 start = driver.odometry().pose;

  // AND while manoeuvring it turns right and discards every frame
  driver.setShift(0);
  bool turned_right = false;
  int ticks = 0;
  while (controller.state() == ReplayState::kManeuver && ticks < 2000) {
    info = driver.tick();
    EXPECT_FALSE(info.pushed);
    turned_right = turned_right || driver.lastCommand().angular_radps < 0.0;
    ++ticks;
  }
  EXPECT_TRUE(turned_right);
  // AND it ends at the goal (x + L, y − Δy, θ − Δθ) with a new time zero
  ASSERT_EQ(controller.state(), ReplayState::kFilling);
  const msg::Pose2 end = relative(start, driver.odometry().pose);
  EXPECT_NEAR(end.theta_rad, -3.0 * kDeg, nav.maneuver_heading_tolerance_deg * kDeg + 1e-3);
  EXPECT_NEAR(end.x_m, nav.maneuver_length_m, 0.03);
  EXPECT_NEAR(end.y_m, -0.03, 0.02);

  // AND then it runs blind: the next estimate needs w new binary images
  pushed = 0;
  info = {};
  for (int i = 0; i < 2000 && !info.estimate; ++i) {
    info = driver.tick();
    pushed += info.pushed ? 1 : 0;
    if (!info.estimate && info.selected) {
      EXPECT_DOUBLE_EQ(driver.lastCommand().angular_radps, 0.0);  // straight while blind
    }
  }
  ASSERT_TRUE(info.estimate);
  EXPECT_EQ(pushed, divs.window_frames + 1);
  EXPECT_EQ(info.shift_columns, 0);
  EXPECT_FALSE(info.maneuver_started);  // |s| < 1: no manoeuvre
  EXPECT_EQ(controller.maneuverCount(), 1);
}

/// Drives a continuous-mode replay with content moved by \a shift_bins until \a estimates
/// estimates have come, and returns the last turn-rate command.
double continuousTurnAfter(int shift_bins, int estimates) {
  const core::DivsParams divs = smallWindow();
  NavParams nav;
  nav.mode = ControlMode::kContinuous;
  nav.ground_weight = 0.0;  // the change vectors alone (the floor is tested in tests/sim)
  const Route route = teachStraight(divs, nav, 300, noTurn);
  ReplayController controller;
  if (controller.configure(divs, nav, test::SyntheticSequence::kWidth,
                           test::SyntheticSequence::kHeight) ||
      !controller.start(&route, {})) {
    return std::nan("");
  }
  ReplayDriver driver(controller, shift_bins * kColumnsPerBin);
  int seen = 0;
  for (int i = 0; i < 3000 && seen < estimates; ++i) {
    seen += driver.tick().estimate ? 1 : 0;
  }
  EXPECT_EQ(controller.state(), ReplayState::kTracking);
  return controller.command(driver.odometry()).angular_radps;
}

TEST(ReplayController, ContinuousModeSteersAgainstTheShift) {
  // GIVEN continuous mode WHEN replay content sits to the right (robot turned left)
  // THEN it turns right; content to the left: it turns left; no shift: straight on
  EXPECT_LT(continuousTurnAfter(+3, 2), -0.01);
  EXPECT_GT(continuousTurnAfter(-3, 2), 0.01);
  EXPECT_NEAR(continuousTurnAfter(0, 2), 0.0, 1e-9);
}

TEST(ReplayController, ContinuousCorrectionIsCappedAndNeverPausesEstimation) {
  for (const bool stabilize : {false, true}) {
    // GIVEN continuous mode on raw frames (corrections capped below the pause threshold) or
    // on stabilised ones (the default, a cap above it), a stiff heading loop and a large shift
    // (10 bins: Δθ clipped to 10°)
    const core::DivsParams divs = smallWindow();
    NavParams nav;
    nav.mode = ControlMode::kContinuous;
    nav.ground_weight = 0.0;  // the change vectors alone (the floor is tested in tests/sim)
    nav.heading_gain_per_s = 10.0;
    nav.stabilize = stabilize;
    if (!stabilize) {
      nav.correction_turn_rate_radps = 0.1;
    }
    const Route route = teachStraight(divs, nav, 300, noTurn);
    ReplayController controller;
    ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
    ReplayDriver driver(controller, 10 * kColumnsPerBin);
    double strongest = 0.0;
    int estimates = 0;
    for (int i = 0; i < 800; ++i) {
      const ReplayFrameInfo info = driver.tick();
      strongest = std::max(strongest, std::abs(driver.lastCommand().angular_radps));
      estimates += info.estimate ? 1 : 0;
      // THEN the correction never pauses estimation
      EXPECT_NE(info.state, ReplayState::kPaused) << stabilize;
    }
    EXPECT_GT(estimates, 50) << stabilize;
    // AND the correction saturates at its cap, never beyond
    EXPECT_NEAR(strongest, nav.correction_turn_rate_radps, 1e-9) << stabilize;
    EXPECT_EQ(nav.correction_turn_rate_radps > nav.pause_turn_rate_radps, stabilize);
  }
}

TEST(ReplayController, UnstabilisedCorrectionsBeyondThePauseThresholdAreRejected) {
  // GIVEN continuous mode without stabilisation and a correction cap above the pause threshold
  NavParams nav;
  nav.mode = ControlMode::kContinuous;
  nav.stabilize = false;
  nav.correction_turn_rate_radps = 0.2;
  nav.pause_turn_rate_radps = 0.12;
  // THEN the parameters are refused: every correction would pause estimation
  ReplayController controller;
  EXPECT_TRUE(controller.configure(smallWindow(), nav, test::SyntheticSequence::kWidth,
                                   test::SyntheticSequence::kHeight));
  nav.correction_turn_rate_radps = 0.1;
  EXPECT_FALSE(controller.configure(smallWindow(), nav, test::SyntheticSequence::kWidth,
                                    test::SyntheticSequence::kHeight));
}

TEST(ReplayController, OpenLoopFollowsTheTaughtProfileWhateverTheShift) {
  // GIVEN open-loop mode and a replay shifted by 5 bins
  const core::DivsParams divs = smallWindow();
  NavParams nav;
  nav.mode = ControlMode::kOpenLoop;
  const Route route = teachStraight(divs, nav, 200, noTurn);
  ReplayController controller;
  ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
  ReplayDriver driver(controller, 5 * kColumnsPerBin);
  int estimates = 0;
  for (int i = 0; i < 500; ++i) {
    estimates += driver.tick().estimate ? 1 : 0;
    // THEN every command is the taught 0.3 m/s straight on
    ASSERT_NEAR(driver.lastCommand().linear_mps, 0.3, 1e-6);
    ASSERT_DOUBLE_EQ(driver.lastCommand().angular_radps, 0.0);
  }
  EXPECT_GT(estimates, 50);
}

TEST(ReplayController, PausesEstimationInTaughtTurnsAndResumesWithATimeZero) {
  // GIVEN a route whose taught turn rate is 0.3 rad/s between 1.0 m and 1.4 m
  const core::DivsParams divs = smallWindow();
  NavParams nav;
  nav.mode = ControlMode::kOpenLoop;
  auto turn = [](double d) { return d >= 1.0 && d < 1.4 ? 0.3 : 0.0; };
  const Route route = teachStraight(divs, nav, 200, turn);
  ReplayController controller;
  ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
  ReplayDriver driver(controller, 0);
  int paused_frames = 0;
  int pushed_after = 0;
  int estimate_after_at = -1;
  bool turned = false;
  for (int i = 0; i < 3000 && !controller.finished(); ++i) {
    const ReplayFrameInfo info = driver.tick();
    const double d = driver.odometry().distance_m;
    turned = turned || driver.lastCommand().angular_radps > 0.2;
    if (!info.selected) {
      continue;
    }
    if (d > 1.02 && d < 1.38) {
      // THEN inside the turn frames are discarded
      EXPECT_EQ(info.state, ReplayState::kPaused) << d;
      EXPECT_FALSE(info.pushed) << d;
      ++paused_frames;
    }
    if (d > 1.42 && estimate_after_at < 0) {
      pushed_after += info.pushed ? 1 : 0;
      if (info.estimate) {
        estimate_after_at = pushed_after;
      }
    }
  }
  // AND the taught turn is driven, and after it the stream refills from a time zero
  EXPECT_TRUE(turned);
  EXPECT_GT(paused_frames, 10);
  EXPECT_GE(estimate_after_at, divs.window_frames);
  EXPECT_LE(estimate_after_at, divs.window_frames + 1);
  // AND the replay ends at the taught length with a zero command
  EXPECT_TRUE(controller.finished());
  EXPECT_DOUBLE_EQ(controller.command(driver.odometry()).linear_mps, 0.0);
  EXPECT_NEAR(driver.odometry().distance_m, route.length_m(), 0.01);
}

}  // namespace
}  // namespace divsnav::nav

namespace divsnav::nav {
namespace {

/// Continuous replay with content moved by \a shift_bins; returns the dead-reckoned lateral
/// drift (\a filter: the drift filter's y) and the turn command right after the first estimate.
std::pair<double, double> afterFirstEstimate(int shift_bins, double lookahead_m,
                                             bool filter = false,
                                             double* filter_heading = nullptr) {
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = ControlMode::kContinuous;
  nav.drift_filter = filter;
  nav.ground_weight = 0.0;  // dead reckoning serves only without the floor
  nav.lateral_lookahead_m = lookahead_m;
  const Route route = test::teachStraight(divs, nav, 300, [](double) { return 0.0; });
  ReplayController controller;
  if (controller.configure(divs, nav, test::SyntheticSequence::kWidth,
                           test::SyntheticSequence::kHeight) ||
      !controller.start(&route, {})) {
    return {std::nan(""), std::nan("")};
  }
  test::ReplayDriver driver(controller, shift_bins * test::kColumnsPerBin);
  for (int i = 0; i < 2000 && !driver.tick().estimate; ++i) {
  }
  if (filter_heading != nullptr) {
    *filter_heading = controller.driving().driftFilter().heading_rad();
  }
  const double lateral =
      filter ? controller.driving().driftFilter().lateral_m() : controller.lateralEstimate_m();
  return {lateral, controller.command(driver.odometry()).angular_radps};
}

TEST(ReplayController, DeadReckonsTheLateralDriftOfTheBlindStart) {
  // GIVEN a replay turned left (content 3 bins right: Δθ = 3°) that drove the blind start
  // (w = 8 frames, 2 cm apart) straight on
  // WHEN the first estimate arrives
  const auto [lateral_left, turn_plain] = afterFirstEstimate(+3, 0.0);
  const auto [lateral_right, turn_plain_right] = afterFirstEstimate(-3, 0.0);
  // THEN the drift of the blind start is dead-reckoned with the first estimate's heading:
  // ≈ 3° · the 0.18 m driven blind (w + 1 frames 2 cm apart, plus the last tick's travel)
  EXPECT_GT(lateral_left, 0.16 * 3.0 * kDeg);
  EXPECT_LT(lateral_left, 0.22 * 3.0 * kDeg);
  EXPECT_LT(lateral_right, 0.0);
  // AND with a lateral lookahead the robot turns right harder than without
  const auto [lateral_with, turn_with] = afterFirstEstimate(+3, 1.0);
  EXPECT_DOUBLE_EQ(lateral_with, lateral_left);
  EXPECT_LT(turn_with, turn_plain);
  EXPECT_LT(turn_plain, 0.0);
  (void)turn_plain_right;
}

TEST(ReplayController, TheDriftFilterReadsTheBlindStartFromItsFirstEstimate) {
  // GIVEN the same replays, steered by the drift filter
  // WHEN the first estimate arrives
  double heading_left = 0.0;
  double heading_right = 0.0;
  const auto [lateral_left, turn_plain] = afterFirstEstimate(+3, 0.0, true, &heading_left);
  const auto [lateral_right, turn_right] = afterFirstEstimate(-3, 0.0, true, &heading_right);
  // THEN it believes the heading error the shift says (3 columns of 60°/50: 3.6°), most of it:
  // the prior weighs little
  const double shift_rad = 3 * core::columnAngle_rad(NavParams{}.ground.camera_hfov_deg, 50);
  EXPECT_NEAR(shift_rad, 3.6 * kDeg, 1e-12);
  EXPECT_GT(heading_left, 0.8 * shift_rad);
  EXPECT_LT(heading_left, shift_rad);
  EXPECT_NEAR(heading_right, -heading_left, 0.2 * kDeg);
  // AND a lateral drift to the same side: at least what the heading made of the ~0.18 m driven
  // blind (the odometry prediction's coupling), plus what the shift's k·y term may explain of
  // the reading, within the prior of the start's offset
  EXPECT_GT(lateral_left, 0.6 * 0.18 * heading_left);
  EXPECT_LT(lateral_left, 0.05);
  EXPECT_LT(lateral_right, 0.0);
  // AND it turns right (left for the mirror image), harder with a lateral lookahead
  EXPECT_LT(turn_plain, 0.0);
  EXPECT_GT(turn_right, 0.0);
  const auto [lateral_with, turn_with] = afterFirstEstimate(+3, 1.0, true);
  EXPECT_DOUBLE_EQ(lateral_with, lateral_left);
  EXPECT_LT(turn_with, turn_plain);
}

}  // namespace
}  // namespace divsnav::nav

namespace divsnav::nav {
namespace {

using test::CameraFault;

struct FaultRun {
  int estimates_after = 0;            // estimates after the fault's first frame
  int maneuvers_after = 0;            // manoeuvres started once it began
  double max_turn_radps = 0.0;        // largest |turn command| once it began
  double low_confidence_at_m = -1.0;  // distance into the fault when the fault signal rose
  bool started = false;
};

/// Replays a route on the path (no shift) in \a mode; after 1 m the camera goes \a fault.
FaultRun replayWithCameraFault(ControlMode mode, CameraFault fault) {
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = mode;
  const Route route = test::teachStraight(divs, nav, 300, [](double) { return 0.0; });
  ReplayController controller;
  FaultRun run;
  if (controller.configure(divs, nav, test::SyntheticSequence::kWidth,
                           test::SyntheticSequence::kHeight) ||
      !controller.start(&route, {})) {
    return run;
  }
  run.started = true;
  test::ReplayDriver driver(controller, 0);
  constexpr double kFaultAt_m = 1.0;
  bool onset_seen = false;
  for (int i = 0; i < 3000 && !controller.finished(); ++i) {
    const bool faulty = driver.odometry().distance_m >= kFaultAt_m;
    driver.setFault(faulty ? fault : CameraFault::kNone);
    const ReplayFrameInfo info = driver.tick();
    if (!faulty) {
      continue;
    }
    // The first faulty frame still differs from the last good one (scene → blank): a real
    // change, which may give one estimate; every later one must not.
    run.estimates_after += info.estimate && onset_seen ? 1 : 0;
    onset_seen = onset_seen || info.selected;
    run.maneuvers_after += info.maneuver_started ? 1 : 0;
    run.max_turn_radps = std::max(run.max_turn_radps, std::abs(driver.lastCommand().angular_radps));
    if (info.low_confidence && run.low_confidence_at_m < 0.0) {
      run.low_confidence_at_m = driver.odometry().distance_m - kFaultAt_m;
    }
  }
  return run;
}

TEST(ReplayController, ABlankOrFrozenCameraNeverSteersAndRaisesLowConfidence) {
  for (const ControlMode mode :
       {ControlMode::kOpenLoop, ControlMode::kPaper, ControlMode::kContinuous}) {
    for (const CameraFault fault : {CameraFault::kFrozen, CameraFault::kBlank}) {
      // GIVEN a replay on the taught path WHEN its camera freezes or goes blank after 1 m
      const FaultRun run = replayWithCameraFault(mode, fault);
      const std::string what =
          std::string(toString(mode)) + (fault == CameraFault::kFrozen ? ", frozen" : ", blank");
      ASSERT_TRUE(run.started) << what;
      // THEN no estimate comes out of it (not s = −(d − 1) from a flat shift vector), no
      // manoeuvre starts and the robot is not steered
      EXPECT_EQ(run.estimates_after, 0) << what;
      EXPECT_EQ(run.maneuvers_after, 0) << what;
      EXPECT_LT(run.max_turn_radps, 1e-3) << what;
      // AND after low_confidence_distance (1.5 m) without a usable estimate the fault signal
      // rises, so the daemon can stop the robot
      EXPECT_GE(run.low_confidence_at_m, NavParams{}.low_confidence_distance_m - 0.05) << what;
      EXPECT_LE(run.low_confidence_at_m, NavParams{}.low_confidence_distance_m + 0.1) << what;
    }
  }
}

TEST(ReplayController, AFrameOfAnotherSizeIsRefusedNotEstimated) {
  // GIVEN a replay whose stream is tracking
  const core::DivsParams divs = smallWindow();
  NavParams nav;
  nav.mode = ControlMode::kOpenLoop;
  const Route route = teachStraight(divs, nav, 200, noTurn);
  ReplayController controller;
  ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
  ReplayDriver driver(controller, 0);
  for (int i = 0; i < 2000 && controller.state() != ReplayState::kTracking; ++i) {
    (void)driver.tick();
  }
  ASSERT_EQ(controller.state(), ReplayState::kTracking);
  // WHEN a frame of another size comes, well past the selection distance
  std::vector<std::uint8_t> small(50 * 20, 9);
  msg::Odometry odo = driver.odometry();
  odo.distance_m += 0.05;
  const ReplayFrameInfo info = controller.onFrame(core::ImageView{small.data(), 50, 20, 50}, odo);
  // THEN it is refused and counted: not selected, no estimate from the stale stream
  EXPECT_TRUE(info.refused);
  EXPECT_FALSE(info.selected);
  EXPECT_FALSE(info.estimate);
  EXPECT_EQ(controller.refusedFrames(), 1u);
  EXPECT_EQ(controller.estimator().refusedFrames(), 0u);  // it never reached the estimator
}

TEST(ReplayController, AFrameCapturedBeforeTheStartIsNotPartOfTheReplay) {
  // GIVEN a replay started from the odometry at t = 1 s
  const core::DivsParams divs = smallWindow();
  NavParams nav;
  const Route route = teachStraight(divs, nav, 200, noTurn);
  ReplayController controller;
  ASSERT_FALSE(controller.configure(divs, nav, test::SyntheticSequence::kWidth,
                                    test::SyntheticSequence::kHeight));
  const msg::Odometry origin{1'000'000'000, 5.0, msg::Pose2{}};
  ASSERT_TRUE(controller.start(&route, origin));
  test::SyntheticSequence sequence;
  // WHEN a frame captured 10 ms before the start comes first
  const ReplayFrameInfo early =
      controller.onFrame(sequence.frame(0, 0), msg::Odometry{990'000'000, 4.999, msg::Pose2{}});
  // THEN it is neither selected nor counted, and the first frame after the start is selection 0
  EXPECT_FALSE(early.selected);
  EXPECT_EQ(controller.lastEstimate().use, msg::FrameUse::kSkipped);
  const ReplayFrameInfo first = controller.onFrame(sequence.frame(1, 0), origin);
  EXPECT_TRUE(first.selected);
  EXPECT_EQ(controller.lastEstimate().selection_index, 0u);
  EXPECT_EQ(controller.lastEstimate().distance_m, 0.0);
}

TEST(ReplayController, RefusesARouteTaughtWithOtherParameters) {
  // GIVEN a route taught with w = 8
  const core::DivsParams taught = smallWindow();
  const Route route = teachStraight(taught, NavParams{}, 100, noTurn);
  ASSERT_GT(route.vectorCount(), 0u);
  // WHEN a replay configured with w = 10 starts on it
  core::DivsParams other = taught;
  other.window_frames = 10;
  ReplayController controller;
  ASSERT_FALSE(controller.configure(other, NavParams{}, test::SyntheticSequence::kWidth,
                                    test::SyntheticSequence::kHeight));
  // THEN it refuses, says why and stays idle
  EXPECT_FALSE(controller.start(&route, {}));
  ASSERT_NE(controller.startRefusal(), nullptr);
  EXPECT_NE(std::string(controller.startRefusal()).find("w "), std::string::npos);
  EXPECT_EQ(controller.state(), ReplayState::kIdle);
  // AND with the route's own parameters it starts
  ASSERT_FALSE(controller.configure(taught, NavParams{}, test::SyntheticSequence::kWidth,
                                    test::SyntheticSequence::kHeight));
  EXPECT_TRUE(controller.start(&route, {}));
  EXPECT_EQ(controller.startRefusal(), nullptr);
}

TEST(ReplayController, IndexAndTimeCorrespondenceAdvanceAsDistanceDoes) {
  // GIVEN the same replay (content 2 bins right, paper mode: manoeuvres and blind refills)
  // paired by distance, by selection index and by time along the taught profile
  std::vector<std::vector<std::size_t>> teach_indices;
  for (const core::CorrespondenceMode mode :
       {core::CorrespondenceMode::kDistance, core::CorrespondenceMode::kIndex,
        core::CorrespondenceMode::kTime}) {
    core::DivsParams divs = smallWindow();
    divs.correspondence = mode;
    NavParams nav;
    nav.mode = ControlMode::kPaper;
    const Route route = teachStraight(divs, nav, 300, noTurn);
    ReplayController controller;
    ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
    ReplayDriver driver(controller, 2 * kColumnsPerBin);
    std::vector<std::size_t> indices;
    for (int i = 0; i < 4000 && !controller.finished(); ++i) {
      const ReplayFrameInfo info = driver.tick();
      if (info.estimate) {
        indices.push_back(info.teach_index);
      }
    }
    EXPECT_GE(controller.maneuverCount(), 3) << core::toString(mode);
    teach_indices.push_back(indices);
  }
  // THEN every mode pairs its estimates with teach vectors that advance along the route, as
  // by distance: never stuck at vector 0, and within a couple of vectors of distance's
  const auto& by_distance = teach_indices[0];
  ASSERT_GE(by_distance.size(), 4u);
  for (std::size_t m = 1; m < teach_indices.size(); ++m) {
    const auto& other = teach_indices[m];
    ASSERT_EQ(other.size(), by_distance.size()) << m;
    EXPECT_GT(other.back(), by_distance.size());
    for (std::size_t i = 0; i < other.size(); ++i) {
      EXPECT_NEAR(static_cast<double>(other[i]), static_cast<double>(by_distance[i]), 2.0)
          << "mode " << m << ", estimate " << i;
    }
  }
}

}  // namespace
}  // namespace divsnav::nav

namespace divsnav::nav {
namespace {

// A continuous replay steered by the drift filter after 0.5 m driven 4° left of the taught
// heading (by odometry) and one confident shift reading of 2.4° (the filter now believes the
// taught heading lies between the two: a heading target that is not 0).
struct FilteredDrive {
  DrivingStage driving;
  msg::Odometry odometry;
  std::int64_t now_ns = 0;
  double heading_offset_rad = 0.0;  // odometry's heading off the taught one

  // Configures continuous mode for a camera of \a hfov_deg and change images of
  // \a window_frames, starts, and drives 0.5 m with the odometry heading \a heading_rad off the
  // taught one.
  ::testing::AssertionResult drive(const Route& route, double heading_rad, double hfov_deg,
                                   int window_frames = 8) {
    core::DivsParams divs;
    divs.window_frames = window_frames;
    NavParams nav;
    nav.mode = ControlMode::kContinuous;
    nav.ground.camera_hfov_deg = hfov_deg;
    if (auto error = driving.configure(divs, nav)) {
      return ::testing::AssertionFailure() << *error;
    }
    driving.start(&route, msg::Odometry{}, true);
    heading_offset_rad = heading_rad;
    for (int i = 1; i <= 50; ++i) {
      now_ns = i * 10'000'000;
      odometry.timestamp_ns = now_ns;
      odometry.distance_m = 0.01 * i;
      odometry.pose = {0.01 * i, 0.0, heading_rad};
      (void)driving.step(odometry, now_ns);
    }
    return ::testing::AssertionSuccess();
  }

  ::testing::AssertionResult start(const Route& route) {
    if (auto driven = drive(route, 4.0 * kDeg, 60.0); !driven) {
      return driven;
    }
    msg::DriftEstimate shift = estimateHere();
    shift.shift_columns = 2;  // 2.4°: 2 of a 60° camera's 50 columns
    shift.confidence = 1.0;
    (void)driving.step(shift, now_ns);
    return ::testing::AssertionSuccess();
  }

  // An estimate from frames taken here (no lever), read in the current odometry heading, with
  // neither a usable shift nor a floor reading.
  [[nodiscard]] msg::DriftEstimate estimateHere() const {
    msg::DriftEstimate e;
    e.timestamp_ns = now_ns;
    e.use = msg::FrameUse::kPushed;
    e.status = msg::EstimateStatus::kEstimate;
    e.distance_m = odometry.distance_m;
    e.reference_distance_m = odometry.distance_m;
    e.reference_offset_rad = heading_offset_rad;
    e.pose = odometry.pose;
    return e;
  }

  // The filter's verdict and Mahalanobis distance of a confident floor reading of
  // \a lateral_m, read \a lookahead_m ahead in the reference heading \a reference_rad.
  std::pair<msg::FilterVerdict, double> offerGround(double lateral_m, double reference_rad,
                                                    double lookahead_m) {
    msg::DriftEstimate e = estimateHere();
    e.ground_valid = true;
    e.ground_confidence = 1.0;
    e.ground_lateral_m = lateral_m;
    e.ground_reference_rad = reference_rad;
    e.ground_lookahead_m = lookahead_m;
    const msg::DrivingFeedback& feedback = driving.step(e, now_ns);
    return {feedback.filter.ground, feedback.filter.ground_mahalanobis2};
  }
};

TEST(EstimationStage, TheFloorSearchCentresWhereTheDriftFilterExpectsTheFloor) {
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = ControlMode::kContinuous;
  const Route route = teachStraight(divs, nav, 300, noTurn);
  constexpr double kLookahead_m = 2.5;
  for (const double reference_deg : {-3.0, 0.0, 5.0}) {
    // GIVEN the drift filter off the path, in heading and to the side
    FilteredDrive drive;
    ASSERT_TRUE(drive.start(route));
    const msg::DrivingFeedback feedback = drive.driving.feedback();
    ASSERT_GT(feedback.filter.lateral_m, 0.01);
    ASSERT_GT(std::abs(feedback.heading_offset_target_rad), 0.5 * kDeg);
    // WHEN the floor grid is read in a reference heading and the estimation stage says where
    // the filter expects its L
    const double reference_rad = reference_deg * kDeg;
    const double expected_m = expectedGroundLateral_m(feedback, reference_rad, kLookahead_m);
    // THEN that is the filter's own prediction: a reading there has no innovation
    const auto [verdict, mahalanobis2] = drive.offerGround(expected_m, reference_rad, kLookahead_m);
    EXPECT_EQ(verdict, msg::FilterVerdict::kAccepted) << reference_deg;
    EXPECT_LT(mahalanobis2, 1e-12) << reference_deg;
    // AND 5 cm beside it (either way) has one
    for (const double miss_m : {-0.05, 0.05}) {
      FilteredDrive other;
      ASSERT_TRUE(other.start(route));
      EXPECT_GT(other.offerGround(expected_m + miss_m, reference_rad, kLookahead_m).second, 1e-3)
          << reference_deg;
    }
  }
}

}  // namespace
}  // namespace divsnav::nav

namespace divsnav::nav {
namespace {

// The filter's state right after a start with the start check's heading \a start_heading_rad
// (none: no start check), in \a mode with control.filter_start_heading = \a std_deg.
msg::DrivingFeedback afterStart(ControlMode mode, double std_deg,
                                std::optional<double> start_heading_rad) {
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = mode;
  nav.filter_start_heading_std_deg = std_deg;
  const Route route = teachStraight(divs, nav, 300, noTurn);
  DrivingStage driving;
  if (auto error = driving.configure(divs, nav)) {
    ADD_FAILURE() << *error;
    return {};
  }
  driving.start(&route, msg::Odometry{}, true, start_heading_rad);
  return driving.feedback();
}

// The drift filter's state after \a readings confident readings of \a shift_columns in a row
// (no floor, no odometry between them), the robot on the taught heading, with a camera of
// \a hfov_deg and change images of \a window_frames. \a prior: its state before them.
msg::DriftFilterState afterShifts(int shift_columns, double hfov_deg, int readings,
                                  int window_frames = 8, msg::DriftFilterState* prior = nullptr) {
  core::DivsParams divs;
  divs.window_frames = window_frames;
  const Route route = teachStraight(divs, NavParams{}, 300, noTurn);
  FilteredDrive drive;
  EXPECT_TRUE(drive.drive(route, 0.0, hfov_deg, window_frames));
  if (prior != nullptr) {
    *prior = drive.driving.feedback().filter;
  }
  msg::DriftEstimate e = drive.estimateHere();
  e.shift_columns = shift_columns;
  e.confidence = 1.0;
  for (int i = 0; i < readings; ++i) {
    EXPECT_EQ(drive.driving.step(e, drive.now_ns).filter.shift, msg::FilterVerdict::kAccepted);
  }
  return drive.driving.feedback().filter;
}

TEST(DrivingStage, TheDriftFilterReadsAShiftAsTheAngleItsColumnsSpan) {
  // GIVEN the default 50 columns; WHEN the filter, whose prior on the heading is wide, takes
  // a window's worth (w = 8) of confident shifts of 5 columns
  // THEN it believes the heading the columns span: 5 · 60°/50 = 6° for a 60° camera (not the
  // 5° the law's gain of 1°/column makes of it), 9° for a 90° one
  const double sixty = afterShifts(5, 60.0, 8).heading_rad;
  EXPECT_NEAR(std::abs(sixty), 6.0 * kDeg, 0.1 * kDeg);
  EXPECT_NEAR(std::abs(afterShifts(5, 90.0, 8).heading_rad), 9.0 * kDeg, 0.15 * kDeg);
  // AND the opposite shift reads the opposite heading
  EXPECT_DOUBLE_EQ(afterShifts(-5, 60.0, 8).heading_rad, -sixty);
}

TEST(DrivingStage, TheDriftFilterWeighsAWindowOfSuccessiveReadingsAsOne) {
  // Successive change images share w − 1 of their w frames, so their readings' errors are
  // nearly the same: the filter takes each with w times one reading's variance.
  const double one_reading_var = std::pow(NavParams{}.filter_shift_std_deg * kDeg, 2.0);
  for (const int w : {8, 25}) {
    // GIVEN change images of w frames and the filter's wide prior on the heading
    msg::DriftFilterState prior;
    // WHEN it takes one confident shift reading
    const msg::DriftFilterState one = afterShifts(5, 60.0, 1, w, &prior);
    const double prior_var = prior.heading_std_rad * prior.heading_std_rad;
    ASSERT_GT(prior.heading_std_rad, 10.0 * kDeg);
    // THEN its heading variance shrinks as by one reading of w times the variance
    EXPECT_NEAR(one.heading_std_rad,
                std::sqrt(1.0 / (1.0 / prior_var + 1.0 / (w * one_reading_var))), 1e-9)
        << "w = " << w;
    // AND w such readings in a row shrink it as one reading of one reading's variance would
    const msg::DriftFilterState window = afterShifts(5, 60.0, w, w);
    EXPECT_NEAR(window.heading_std_rad, std::sqrt(1.0 / (1.0 / prior_var + 1.0 / one_reading_var)),
                1e-9)
        << "w = " << w;
    // AND the heading they give is the one that reading would give (5 columns, about 6°,
    // shrunk by the prior)
    EXPECT_NEAR(std::abs(window.heading_rad),
                5.0 * core::columnAngle_rad(60.0, 50) * prior_var / (prior_var + one_reading_var),
                1e-9)
        << "w = " << w;
  }
}

TEST(DrivingStage, TheStartChecksHeadingIsTheDriftFiltersFirstReading) {
  // GIVEN a replay that the start check found turned 10° right of the route's start heading
  const double start_heading_rad = -10.0 * kDeg;
  // WHEN continuous mode starts with that heading as a reading of σ 2°
  const msg::DrivingFeedback seeded = afterStart(ControlMode::kContinuous, 2.0, start_heading_rad);
  // THEN the drift filter believes it before the first metre, sure of it to about the reading's
  // σ, and the taught heading it steers to (and reads the floor in) lies 10° left of the
  // robot's
  EXPECT_NEAR(seeded.filter.heading_rad, start_heading_rad, 0.5 * kDeg);
  EXPECT_LT(seeded.filter.heading_std_rad, 2.0 * kDeg);
  EXPECT_NEAR(seeded.heading_offset_target_rad, -seeded.filter.heading_rad, 1e-12);
  EXPECT_EQ(seeded.filter.lateral_m, 0.0);
  // AND without a start check, or with the reading switched off, it starts at ψ = 0 with its
  // wide prior
  for (const msg::DrivingFeedback& plain :
       {afterStart(ControlMode::kContinuous, 2.0, std::nullopt),
        afterStart(ControlMode::kContinuous, 0.0, start_heading_rad)}) {
    EXPECT_EQ(plain.filter.heading_rad, 0.0);
    EXPECT_GT(plain.filter.heading_std_rad, 10.0 * kDeg);
    EXPECT_EQ(plain.heading_offset_target_rad, 0.0);
  }
  // AND paper mode ignores it: no filter state, the taught heading as the target
  const msg::DrivingFeedback paper = afterStart(ControlMode::kPaper, 2.0, start_heading_rad);
  EXPECT_EQ(paper.filter.heading_rad, 0.0);
  EXPECT_EQ(paper.filter.heading_std_rad, 0.0);
  EXPECT_EQ(paper.heading_offset_target_rad, 0.0);
}

}  // namespace
}  // namespace divsnav::nav

namespace divsnav::nav {
namespace {

TEST(ReplayController, AReplayOfTheTeachsOwnFramesPairsEveryVectorWithItsOwn) {
  for (const ControlMode control : {ControlMode::kOpenLoop, ControlMode::kContinuous}) {
    for (const core::CorrespondenceMode mode :
         {core::CorrespondenceMode::kDistance, core::CorrespondenceMode::kVisual}) {
      // GIVEN a taught straight route of 300 frames, every one selected
      core::DivsParams divs = smallWindow();
      divs.correspondence = mode;
      NavParams nav;
      nav.mode = control;
      const Route route = teachStraight(divs, nav, 300, noTurn);
      ASSERT_GT(route.vectorCount(), 250u);
      ReplayController controller;
      ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
      // WHEN the replay sees the very frames the teach saw, at the very same odometry
      test::SyntheticSequence sequence;
      std::size_t estimates = 0;
      for (int k = 0; k < 300; ++k) {
        const msg::Odometry odometry = test::taughtOdometry(k);
        const ReplayFrameInfo info = controller.onFrame(sequence.frame(k, 0), odometry);
        (void)controller.command(odometry);
        if (info.estimate) {
          // THEN its n-th change vector (the same frames as the teach's n-th) is paired with
          // the teach's n-th, by distance and by the vectors themselves: not one ahead or behind
          EXPECT_EQ(info.teach_index, estimates)
              << toString(control) << ", " << core::toString(mode) << ", frame " << k;
          EXPECT_DOUBLE_EQ(route.vectorDistance_m()[static_cast<std::size_t>(info.teach_index)],
                           odometry.distance_m);
          ++estimates;
        }
      }
      EXPECT_EQ(estimates, route.vectorCount())
          << toString(control) << ", " << core::toString(mode);
    }
  }
}

}  // namespace
}  // namespace divsnav::nav
