// The real-time path must not allocate: after warm-up, a replay step (stream update, WINC,
// selection, correspondence, control law) performs zero heap allocations. This executable
// links the counting operator new (tests/support).

#include <gtest/gtest.h>

#include <vector>

#include "allocation_counter.h"
#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/drift_filter.h"
#include "divsnav/core/frame_selector.h"
#include "divsnav/core/ground_profile.h"
#include "synthetic_corridor.h"

namespace divsnav::core {
namespace {

TEST(Allocations, TheCounterSeesAllocations) {
  // GIVEN the counting allocator, an allocation is seen (so a zero below means something)
  const auto before = test::allocations();
  auto* v = new std::vector<int>(100);
  EXPECT_GE(test::allocations() - before, 2U);
  delete v;
}

TEST(Allocations, ReplayStepAllocatesNothingAfterWarmUp) {
  // GIVEN a configured estimator, a teach route and pre-rendered frames
  const int width = 320;
  const int height = 240;
  DivsParams p;
  for (const auto mode : {ShiftSelection::kHillClimb, ShiftSelection::kArgmax}) {
    for (const auto correspondence : {CorrespondenceMode::kDistance, CorrespondenceMode::kTime,
                                      CorrespondenceMode::kIndex, CorrespondenceMode::kVisual}) {
      p.selection = mode;
      p.correspondence = correspondence;
      DriftEstimator estimator;
      ASSERT_FALSE(estimator.configure(p, width, height).has_value());
      const eval::CorridorScene scene(9);
      std::vector<cv::Mat> frames;
      for (int k = 0; k < 60; ++k) {
        frames.push_back(scene.render(0.015 * k, 0.01, 0.0, width, height));
      }
      const std::size_t n = 200;
      std::vector<double> time(n);
      std::vector<double> distance(n);
      std::vector<ChangeValue> vectors(n * static_cast<std::size_t>(p.bins));
      for (std::size_t i = 0; i < n; ++i) {
        time[i] = 0.05 * static_cast<double>(i);
        distance[i] = 0.015 * static_cast<double>(i);
        for (int j = 0; j < p.bins; ++j) {
          vectors[i * static_cast<std::size_t>(p.bins) + static_cast<std::size_t>(j)] =
              static_cast<float>((i * 7 + static_cast<std::size_t>(j) * 3) % 11);
        }
      }
      const TeachRoute route{TeachTrack{time, distance, {}}, vectors, p.bins, {}, {}};
      FrameSelector selector(p.selection_distance_m);
      auto run = [&](int first, int count) {
        int valid = 0;
        for (int k = first; k < first + count; ++k) {
          const auto& frame = frames[static_cast<std::size_t>(k)];
          const double d = 0.015 * k;
          if (!selector.offer(d)) {
            continue;
          }
          const ImageView view{frame.data, frame.cols, frame.rows,
                               static_cast<std::ptrdiff_t>(frame.step)};
          const DriftResult r =
              estimator.step(view, StepPosition{static_cast<std::size_t>(k), 0.05 * k, d}, route);
          valid += r.valid() ? 1 : 0;
        }
        return valid;
      };
      run(0, 30);  // warm-up: the stream fills
      // WHEN steps run after warm-up, including a time zero
      const auto before = test::allocations();
      const int valid = run(30, 20);
      estimator.timeZero();
      run(50, 10);
      const auto allocations = test::allocations() - before;
      // THEN estimates were produced and not one allocation happened
      EXPECT_GT(valid, 0);
      EXPECT_EQ(allocations, 0U) << toString(mode) << "/" << toString(correspondence);
    }
  }
}

}  // namespace
}  // namespace divsnav::core

namespace divsnav::core {
namespace {

TEST(Allocations, DriftFilterAllocatesNothing) {
  // GIVEN a drift filter, with and without the heading-drift state, WHEN it resets, predicts
  // and takes measurements (bias learning on and off) THEN nothing allocates
  DriftFilterParams with_bias;
  with_bias.initial_bias_std_rad_per_m = 0.02;
  with_bias.bias_process_std_rad_per_m = 0.0002;
  for (const DriftFilterParams& params : {DriftFilterParams{}, with_bias}) {
    DriftFilter filter;
    const auto before = test::allocations();
    filter.reset(params);
    for (int k = 0; k < 1000; ++k) {
      filter.setBiasLearning(k % 200 < 150);
      filter.predict(0.015, 0.0001 * k);
      (void)filter.updateShift(0.01, 0.001, 0.5, 0.2);
      (void)filter.updateGround(0.02, 2.5, -0.001, 0.5, 0.2);
    }
    EXPECT_EQ(test::allocations() - before, 0U);
    EXPECT_GT(filter.accepted(), 0U);
  }
}

TEST(Allocations, GroundProfileAllocatesNothingAfterConfigure) {
  // GIVEN a ground profile on the frame itself and on its box downscale by 2 and 3, and textured
  // frames of the camera's size
  const eval::CorridorScene scene(4);
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 8; ++k) {
    frames.push_back(scene.render(0.015 * k, 0.0, 0.0, 320, 240));
  }
  for (const int downscale : {1, 2, 3}) {
    GroundParams params;
    params.downscale = downscale;
    GroundProfile profile;
    ASSERT_FALSE(profile.configure(params, DivsParams{}, 320, 240).has_value());
    // WHEN it samples frames, becomes ready, calibrates and is reset THEN nothing allocates
    const auto before = test::allocations();
    int ready = 0;
    for (int k = 0; k < 60; ++k) {
      const cv::Mat& frame = frames[static_cast<std::size_t>(k % 8)];
      ready += profile.push(ImageView{frame.data, frame.cols, frame.rows,
                                      static_cast<std::ptrdiff_t>(frame.step)},
                            0.002 * (k % 5))
                   ? 1
                   : 0;
      if (k == 40) {
        profile.reset();
      }
    }
    EXPECT_EQ(test::allocations() - before, 0U) << "downscale " << downscale;
    EXPECT_GT(ready, 0) << "downscale " << downscale;
  }
}

}  // namespace
}  // namespace divsnav::core
