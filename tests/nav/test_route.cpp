#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "divsnav/core/params.h"
#include "divsnav/nav/route.h"
#include "divsnav/nav/teach_recorder.h"
#include "synthetic_sequence.h"

namespace divsnav::nav {
namespace {

TEST(Route, StorageFitsTheBudgetPerFrame) {
  // GIVEN a route for the paper's d = 50 with the default 48-bin ground vectors
  Route route;
  route.reserve(10, 50, core::GroundParams{}.bins);
  // THEN one selected frame costs at most 256 bytes (DESIGN.md §5)
  EXPECT_LE(route.bytesPerFrame(), 256u);
  EXPECT_GE(route.bytesPerFrame(), 2u * (50 + 48));  // the two vectors' codes alone
}

TEST(Route, StoredVectorsDecodeWithinHalfACode) {
  // GIVEN a route with 6-bin change vectors and 4-bin ground vectors
  Route route;
  route.reserve(2, 6, 4);
  const std::vector<core::ChangeValue> v = {0.0f, 1.04f, 1234.5f, 7.25f, 3071.96f, 0.5f};
  const std::vector<core::ChangeValue> g = {2.0f, 0.0f, 10.0f, 3.3f};
  // WHEN both are stored, and a vector without its ground vector is offered
  EXPECT_FALSE(route.appendVector(0.0, 0.0, v, g));  // no profile entry for it yet
  ASSERT_TRUE(route.appendProfile(0.0, 0.0, {}, {}));
  ASSERT_TRUE(route.appendVector(0.0, 0.0, v, g));
  EXPECT_FALSE(route.appendVector(0.0, 0.0, v));
  // THEN they read back within half a code of the largest value, zeros exactly
  std::vector<core::ChangeValue> out(6), ground(4);
  route.vector(0, out);
  route.groundVector(0, ground);
  for (std::size_t i = 0; i < v.size(); ++i) {
    EXPECT_NEAR(out[i], v[i], 0.5 * 3071.96 / 65535.0) << i;
  }
  for (std::size_t i = 0; i < g.size(); ++i) {
    EXPECT_NEAR(ground[i], g[i], 0.5 * 10.0 / 65535.0) << i;
  }
  EXPECT_EQ(out[0], 0.0f);
  // AND the estimator's view decodes the same values
  std::vector<core::ChangeValue> scratch(6);
  const auto view = route.teachRoute().vector(0, scratch);
  EXPECT_EQ(std::vector<core::ChangeValue>(view.begin(), view.end()), out);
}

TEST(Route, AppendsRefuseBeyondCapacityAndWrongSizes) {
  // GIVEN a route with room for two frames of 3-bin vectors
  Route route;
  route.reserve(2, 3);
  const std::vector<core::ChangeValue> v3 = {1.0f, 2.0f, 3.0f};
  const std::vector<core::ChangeValue> v2 = {1.0f, 2.0f};
  // WHEN three entries are appended THEN the third is refused
  EXPECT_TRUE(route.appendProfile(0.0, 0.0, {}, {}));
  EXPECT_TRUE(route.appendProfile(0.1, 0.015, {}, {}));
  EXPECT_FALSE(route.appendProfile(0.2, 0.03, {}, {}));
  // AND a vector of the wrong length is refused
  EXPECT_FALSE(route.appendVector(0.0, 0.0, v2));
  EXPECT_TRUE(route.appendVector(0.0, 0.0, v3));
  EXPECT_EQ(route.vectorCount(), 1u);
  std::vector<core::ChangeValue> out(3);
  route.vector(0, out);
  EXPECT_NEAR(out[2], 3.0f, 1e-4);
  EXPECT_DOUBLE_EQ(route.length_m(), 0.015);
}

/// A route of \a frames frames of d-bin vectors and g-bin ground vectors with random content;
/// every fifth frame (and the first three) has no vector, like a teach paused in a turn.
void fillRandomRoute(Route& route, std::size_t frames, int d, int g, unsigned seed) {
  route.reserve(frames, d, g);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> change(0.0f, 500.0f);
  std::uniform_real_distribution<double> value(0.0, 500.0);
  std::vector<core::ChangeValue> v(static_cast<std::size_t>(d)), gv(static_cast<std::size_t>(g));
  double distance_m = 0.0;
  for (std::size_t i = 0; i < frames; ++i) {
    distance_m += 0.015 + 0.001 * value(rng) / 500.0;
    const double time_s = 0.05 * static_cast<double>(i);
    ASSERT_TRUE(route.appendProfile(time_s, distance_m,
                                    msg::Pose2{0.01 * value(rng), -0.002 * value(rng), 0.1},
                                    msg::Twist{0.3, 0.001 * value(rng)}));
    if (i < 3 || i % 5 == 0) {
      continue;
    }
    for (auto& x : v) {
      x = change(rng);
    }
    for (auto& x : gv) {
      x = change(rng);
    }
    ASSERT_TRUE(route.appendVector(time_s, distance_m, v, gv));
  }
}

TEST(Route, RecordsRebuildTheRouteBitForBit) {
  // GIVEN a route of 200 frames with d = 50, g = 32, some frames without vectors
  Route a;
  fillRandomRoute(a, 200, 50, 32, 7);
  ASSERT_EQ(a.vectorCount(), 200u - 3u - 40u + 1u);  // i < 3 or i % 5 == 0: 3 + 40 - 1 (i = 0)
  // WHEN another route is rebuilt from its records, one at a time
  Route b;
  b.reserve(200, 50, 32);
  for (std::size_t i = 0; i < a.profileSize(); ++i) {
    const RouteFrameRecord r = a.record(i);
    EXPECT_EQ(r.has_vector, a.vectorIndexOf(i) >= 0) << i;
    ASSERT_TRUE(b.append(r)) << i;
  }
  // THEN both tables are identical: profile, vector entries, codes and scales
  ASSERT_EQ(b.profileSize(), a.profileSize());
  ASSERT_EQ(b.vectorCount(), a.vectorCount());
  for (std::size_t i = 0; i < a.profileSize(); ++i) {
    EXPECT_EQ(b.profileTime_s()[i], a.profileTime_s()[i]);
    EXPECT_EQ(b.profileDistance_m()[i], a.profileDistance_m()[i]);
    EXPECT_EQ(b.pose(i).x_m, a.pose(i).x_m);
    EXPECT_EQ(b.pose(i).y_m, a.pose(i).y_m);
    EXPECT_EQ(b.command(i).angular_radps, a.command(i).angular_radps);
    EXPECT_EQ(b.vectorIndexOf(i), a.vectorIndexOf(i));
    const RouteFrameRecord ra = a.record(i);
    const RouteFrameRecord rb = b.record(i);
    EXPECT_EQ(std::memcmp(&ra.codes, &rb.codes, sizeof ra.codes), 0);
    EXPECT_EQ(std::memcmp(&ra.ground_codes, &rb.ground_codes, sizeof ra.ground_codes), 0);
    EXPECT_EQ(ra.scale, rb.scale);
    EXPECT_EQ(ra.ground_scale, rb.ground_scale);
  }
  std::vector<core::ChangeValue> va(50), vb(50), ga(32), gb(32);
  for (std::size_t i = 0; i < a.vectorCount(); ++i) {
    EXPECT_EQ(b.vectorSelectionIndex()[i], a.vectorSelectionIndex()[i]);
    EXPECT_EQ(b.vectorDistance_m()[i], a.vectorDistance_m()[i]);
    EXPECT_EQ(b.teachRoute().track.time_s[i], a.teachRoute().track.time_s[i]);
    a.vector(i, va);
    b.vector(i, vb);
    a.groundVector(i, ga);
    b.groundVector(i, gb);
    EXPECT_EQ(va, vb) << i;
    EXPECT_EQ(ga, gb) << i;
  }
}

TEST(Route, AppendRefusesMisSizedOutOfOrderAndBeyondCapacity) {
  // GIVEN a route of 10 frames with d = 8, g = 4, and an empty one with room for 2 frames
  Route a;
  fillRandomRoute(a, 10, 8, 4, 3);
  Route b;
  b.reserve(2, 8, 4);
  // WHEN a record with a vector is appended out of order THEN it is refused
  ASSERT_TRUE(a.record(4).has_vector);
  EXPECT_FALSE(b.append(a.record(4)));
  EXPECT_TRUE(b.empty());
  // AND records of other sizes are refused
  Route other;
  fillRandomRoute(other, 5, 6, 4, 1);
  EXPECT_FALSE(b.append(other.record(0)));
  // AND the capacity is respected
  EXPECT_TRUE(b.append(a.record(0)));
  EXPECT_TRUE(b.append(a.record(1)));
  EXPECT_FALSE(b.append(a.record(2)));
  EXPECT_EQ(b.profileSize(), 2u);
  // AND a route whose d does not fit a record refuses records
  Route wide;
  wide.reserve(2, kMaxRecordBins + 1, 0);
  EXPECT_FALSE(wide.recordable());
  RouteFrameRecord r;
  r.bins = kMaxRecordBins + 1;
  EXPECT_FALSE(wide.append(r));
}

TEST(Route, SecondVectorForOneFrameIsRefused) {
  Route route;
  route.reserve(2, 2);
  const std::vector<core::ChangeValue> v = {1.0f, 2.0f};
  ASSERT_TRUE(route.appendProfile(0.0, 0.0, {}, {}));
  EXPECT_TRUE(route.appendVector(0.0, 0.0, v));
  EXPECT_FALSE(route.appendVector(0.0, 0.0, v));
  EXPECT_EQ(route.vectorCount(), 1u);
}

TEST(ProfileCursor, InterpolatesCommandAndPoseByDistance) {
  // GIVEN a profile at 0 m (0.2 m/s, 0 rad/s, x 0) and 1 m (0.4 m/s, 0.1 rad/s, x 1, θ 0.2)
  Route route;
  route.reserve(4, 2);
  ASSERT_TRUE(route.appendProfile(0.0, 0.0, msg::Pose2{0.0, 0.0, 0.0}, msg::Twist{0.2, 0.0}));
  ASSERT_TRUE(route.appendProfile(5.0, 1.0, msg::Pose2{1.0, 0.0, 0.2}, msg::Twist{0.4, 0.1}));
  ProfileCursor cursor(&route);
  // WHEN read at 0.25 m THEN values are a quarter of the way
  const ProfileCursor::Sample s = cursor.at(0.25);
  EXPECT_NEAR(s.command.linear_mps, 0.25, 1e-6);
  EXPECT_NEAR(s.command.angular_radps, 0.025, 1e-6);
  EXPECT_NEAR(s.pose.x_m, 0.25, 1e-6);
  EXPECT_NEAR(s.pose.theta_rad, 0.05, 1e-6);
  // AND beyond the end the last entry holds
  EXPECT_NEAR(cursor.at(3.0).command.linear_mps, 0.4, 1e-6);
  // AND a lookup behind the cursor still answers correctly
  EXPECT_NEAR(cursor.at(0.5).command.linear_mps, 0.3, 1e-6);
}

TEST(TeachRecorder, RecordsVectorsOnceTheStreamHoldsWBinaryImages) {
  // GIVEN a recorder with w = 5 and frames 2 cm apart (q = 1.5 cm: every frame is selected)
  core::DivsParams divs;
  divs.window_frames = 5;
  TeachRecorder recorder;
  ASSERT_FALSE(recorder.configure(divs, NavParams{}, test::SyntheticSequence::kWidth,
                                  test::SyntheticSequence::kHeight, 100));
  test::SyntheticSequence sequence;
  recorder.start(msg::Odometry{1'000'000'000, 3.0, msg::Pose2{1.0, 2.0, 0.5}});
  std::vector<TeachFrameResult> results;
  for (int k = 0; k < 12; ++k) {
    msg::Odometry odo{1'000'000'000 + k * 66'000'000LL, 3.0 + 0.02 * k,
                      msg::Pose2{1.0 + 0.02 * k * 0.8776, 2.0 + 0.02 * k * 0.4794, 0.5}};
    results.push_back(recorder.offer(sequence.frame(k, 0), odo, msg::Twist{0.3, 0.0}));
  }
  // THEN the first frame is selected (eq. 1) and it and the next w − 1 frames only add
  // profile entries (w binary images need w + 1 frames)
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(results[static_cast<std::size_t>(k)], TeachFrameResult::kProfile) << k;
  }
  for (int k = 5; k < 12; ++k) {
    EXPECT_EQ(results[static_cast<std::size_t>(k)], TeachFrameResult::kVector) << k;
  }
  const Route& route = recorder.route();
  EXPECT_EQ(route.profileSize(), 12u);
  EXPECT_EQ(route.vectorCount(), 7u);
  // AND distances, times and poses are relative to the start sample
  EXPECT_NEAR(route.profileDistance_m()[11], 0.22, 1e-9);
  EXPECT_NEAR(route.profileTime_s()[11], 11 * 0.066, 1e-9);
  EXPECT_NEAR(route.pose(11).x_m, 0.22, 1e-4);
  EXPECT_NEAR(route.pose(11).y_m, 0.0, 1e-4);
  EXPECT_NEAR(route.pose(11).theta_rad, 0.0, 1e-6);
  EXPECT_NEAR(route.vectorDistance_m()[0], 0.10, 1e-9);
  // AND each vector knows the selection index of its frame (eq. 11)
  ASSERT_EQ(route.vectorSelectionIndex().size(), 7u);
  EXPECT_EQ(route.vectorSelectionIndex()[0], 5u);
  EXPECT_EQ(route.vectorSelectionIndex()[6], 11u);
  // AND the route records what it was taught with
  EXPECT_EQ(route.params().divs.window_frames, 5);
  EXPECT_EQ(route.params().width, test::SyntheticSequence::kWidth);
  EXPECT_EQ(route.params().height, test::SyntheticSequence::kHeight);
  EXPECT_EQ(route.params().ground, NavParams{}.ground);
}

TEST(TeachRecorder, AFrameCapturedBeforeTheStartIsNotPartOfTheRoute) {
  // GIVEN a teach started at t = 1 s (the daemon's origin is the newest odometry when the
  // command comes; a frame captured just before may still be on its way)
  TeachRecorder recorder;
  ASSERT_FALSE(recorder.configure(core::DivsParams{}, NavParams{}, test::SyntheticSequence::kWidth,
                                  test::SyntheticSequence::kHeight, 100));
  test::SyntheticSequence sequence;
  recorder.start(msg::Odometry{1'000'000'000, 3.0, msg::Pose2{}});
  // WHEN the first frame offered was captured 10 ms before the start
  const TeachFrameResult early = recorder.offer(
      sequence.frame(0, 0), msg::Odometry{990'000'000, 2.999, msg::Pose2{}}, msg::Twist{0.3, 0.0});
  // THEN it is skipped, and the route's first frame is the first one taken after the start, at a
  // time and distance that are not negative (a route file refuses those)
  EXPECT_EQ(early, TeachFrameResult::kSkipped);
  EXPECT_EQ(recorder.route().profileSize(), 0u);
  EXPECT_EQ(recorder.offer(sequence.frame(1, 0), msg::Odometry{1'000'000'000, 3.0, msg::Pose2{}},
                           msg::Twist{0.3, 0.0}),
            TeachFrameResult::kProfile);
  ASSERT_EQ(recorder.route().profileSize(), 1u);
  EXPECT_EQ(recorder.route().profileTime_s()[0], 0.0);
  EXPECT_EQ(recorder.route().profileDistance_m()[0], 0.0);
}

TEST(TeachRecorder, RefusesFramesOfAnotherSize) {
  // GIVEN a recording teach whose stream is ready
  core::DivsParams divs;
  divs.window_frames = 3;
  TeachRecorder recorder;
  ASSERT_FALSE(recorder.configure(divs, NavParams{}, test::SyntheticSequence::kWidth,
                                  test::SyntheticSequence::kHeight, 100));
  test::SyntheticSequence sequence;
  recorder.start(msg::Odometry{});
  int k = 0;
  for (; k < 6; ++k) {
    msg::Odometry odo{k * 66'000'000LL, 0.02 * k, msg::Pose2{0.02 * k, 0.0, 0.0}};
    (void)recorder.offer(sequence.frame(k, 0), odo, msg::Twist{0.3, 0.0});
  }
  ASSERT_EQ(recorder.route().vectorCount(), 3u);
  // WHEN a frame of another size arrives (a camera that changed its format), selected by
  // distance
  std::vector<std::uint8_t> small(50 * 20, 7);
  const msg::Odometry odo{k * 66'000'000LL, 0.02 * k, msg::Pose2{0.02 * k, 0.0, 0.0}};
  const TeachFrameResult result =
      recorder.offer(core::ImageView{small.data(), 50, 20, 50}, odo, msg::Twist{0.3, 0.0});
  // THEN it is refused and counted: no profile entry, and above all no stale vector
  EXPECT_EQ(result, TeachFrameResult::kRefused);
  EXPECT_EQ(recorder.refusedFrames(), 1u);
  EXPECT_EQ(recorder.route().profileSize(), 6u);
  EXPECT_EQ(recorder.route().vectorCount(), 3u);
  // AND the next good frame is recorded as usual
  EXPECT_EQ(recorder.offer(sequence.frame(k, 0), odo, msg::Twist{0.3, 0.0}),
            TeachFrameResult::kVector);
}

TEST(Route, IncompatibleTeachParametersAreNamed) {
  // GIVEN the parameters a route was taught with
  RouteParams taught;
  taught.width = 640;
  taught.height = 480;
  // THEN the same ones, or ones that differ only in how vectors are compared, are compatible
  EXPECT_EQ(incompatibility(taught, taught), nullptr);
  RouteParams comparison = taught;
  comparison.divs.correlation_window = 7;
  comparison.divs.heading_gain_deg_per_column = 2.0;
  comparison.divs.selection = core::ShiftSelection::kArgmax;
  comparison.divs.correspondence = core::CorrespondenceMode::kVisual;
  comparison.ground.max_offset_m = 0.3;
  EXPECT_EQ(incompatibility(taught, comparison), nullptr);
  // AND each parameter that shapes the vectors is named when it differs
  const auto differs = [&](auto change, const char* word) {
    RouteParams replay = taught;
    change(replay);
    const char* reason = incompatibility(taught, replay);
    ASSERT_NE(reason, nullptr) << word;
    EXPECT_NE(std::string(reason).find(word), std::string::npos) << reason;
  };
  differs([](RouteParams& r) { r.width = 320; }, "frame size");
  differs([](RouteParams& r) { r.height = 240; }, "frame size");
  differs([](RouteParams& r) { r.divs.window_frames = 24; }, "w ");
  differs([](RouteParams& r) { r.divs.bins = 40; }, "d ");
  differs([](RouteParams& r) { r.divs.selection_distance_m = 0.02; }, "q ");
  differs([](RouteParams& r) { r.divs.downscale = 2; }, "downscale");
  differs([](RouteParams& r) { r.divs.otsu_region = core::OtsuRegion::kUpper; }, "Otsu");
  differs([](RouteParams& r) { r.ground.bins = 16; }, "floor");
  differs([](RouteParams& r) { r.ground.camera_height_m = 0.4; }, "floor");
  differs([](RouteParams& r) { r.ground.camera_pitch_deg = 5.0; }, "floor");
  differs([](RouteParams& r) { r.ground.camera_hfov_deg = 70.0; }, "floor");
  differs([](RouteParams& r) { r.ground.far_m = 4.0; }, "floor");
  differs([](RouteParams& r) { r.ground.downscale = r.ground.downscale == 1 ? 2 : 1; },
          "ground_downscale");
}

TEST(TeachRecorder, TurnsResetTheStreamSoNoVectorMixesATurnIn) {
  // GIVEN a recorder (w = 5, pause above 0.12 rad/s) and an operator turning at 0.3 rad/s
  // between frames 10 and 14
  core::DivsParams divs;
  divs.window_frames = 5;
  TeachRecorder recorder;
  ASSERT_FALSE(recorder.configure(divs, NavParams{}, test::SyntheticSequence::kWidth,
                                  test::SyntheticSequence::kHeight, 100));
  test::SyntheticSequence sequence;
  recorder.start(msg::Odometry{});
  std::vector<TeachFrameResult> results;
  for (int k = 0; k < 30; ++k) {
    const bool turning = k >= 10 && k < 14;
    msg::Odometry odo{k * 66'000'000LL, 0.02 * k, msg::Pose2{0.02 * k, 0.0, 0.0}};
    results.push_back(
        recorder.offer(sequence.frame(k, 0), odo, msg::Twist{0.3, turning ? 0.3 : 0.0}));
  }
  // THEN frames in the turn, and the w frames after it, carry no vector
  for (int k = 10; k < 19; ++k) {
    EXPECT_EQ(results[static_cast<std::size_t>(k)], TeachFrameResult::kProfile) << k;
  }
  EXPECT_EQ(results[9], TeachFrameResult::kVector);
  EXPECT_EQ(results[19], TeachFrameResult::kVector);
  EXPECT_EQ(recorder.route().profileSize(), 30u);
}

}  // namespace
}  // namespace divsnav::nav
