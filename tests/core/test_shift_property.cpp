// Property tests of the whole estimator: a textured corridor walked forward (real perspective
// and parallax), replayed with every frame moved k change-vector columns sideways, must give
// shift k with the DESIGN.md sign, for k = −10 … 10, whatever the lighting gain.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "divsnav/core/divs_stream.h"
#include "divsnav/core/shift_estimator.h"
#include "divsnav/core/shift_selector.h"
#include "synthetic_corridor.h"

namespace divsnav::core {
namespace {

constexpr int kWidth = 600;  // 12 pixels per change-vector column with d = 50
constexpr int kHeight = 240;
constexpr int kColumnPx = kWidth / 50;
constexpr int kMarginPx = 10 * kColumnPx;
constexpr int kWideWidth = kWidth + 2 * kMarginPx;

// The teach walk, rendered once on frames wide enough to crop any shift from.
const std::vector<cv::Mat>& wideWalk() {
  static const std::vector<cv::Mat> frames = [] {
    const eval::CorridorScene scene(2024);
    // Horizontal field of view of the crop is 60°; the wide frame sees more at the sides.
    const double f = 0.5 * kWidth / std::tan(M_PI / 6.0);
    const double wide_hfov_deg = 360.0 / M_PI * std::atan(0.5 * kWideWidth / f);
    std::vector<cv::Mat> out;
    for (int k = 0; k < 34; ++k) {
      out.push_back(scene.render(0.015 * k, 0.0, 0.0, kWideWidth, kHeight, wide_hfov_deg));
    }
    return out;
  }();
  return frames;
}

// The frame seen when the content sits shift_px to the right of the teach view.
cv::Mat crop(const cv::Mat& wide, int shift_px, double gain) {
  cv::Mat out;
  wide(cv::Rect(kMarginPx - shift_px, 0, kWidth, kHeight)).convertTo(out, CV_8U, gain);
  return out;
}

ImageView viewOf(const cv::Mat& image) {
  return ImageView{image.data, image.cols, image.rows, static_cast<std::ptrdiff_t>(image.step)};
}

// Runs teach (shift 0, gain 1) and replay (shift, gain) streams side by side and returns the
// selected shift of every frame once both have change vectors.
std::vector<int> estimatedShifts(int shift_columns, double gain, ShiftSelection mode) {
  const DivsParams p;
  DivsStream teach;
  DivsStream replay;
  EXPECT_FALSE(teach.configure(p, kWidth, kHeight).has_value());
  EXPECT_FALSE(replay.configure(p, kWidth, kHeight).has_value());
  ShiftEstimator estimator;
  EXPECT_FALSE(estimator.configure(p.bins, p.correlation_window).has_value());
  ShiftSelector selector(mode);
  std::vector<int> pairs;
  for (int s = -(p.bins - 1); s <= p.bins - 1; ++s) {
    pairs.push_back(estimator.pairCount(s));
  }
  std::vector<double> shift_vector(static_cast<std::size_t>(estimator.shiftVectorSize()));
  std::vector<int> shifts;
  for (const cv::Mat& wide : wideWalk()) {
    const cv::Mat t = crop(wide, 0, 1.0);
    const cv::Mat r = crop(wide, shift_columns * kColumnPx, gain);
    const bool ready = teach.push(viewOf(t));
    replay.push(viewOf(r));
    if (ready) {
      estimator.estimate(teach.changeVector(), replay.changeVector(), shift_vector);
      shifts.push_back(selector.select(shift_vector, pairs).shift_columns);
    }
  }
  return shifts;
}

class ShiftProperty : public testing::TestWithParam<int> {};

TEST_P(ShiftProperty, SideShiftOfKColumnsIsEstimatedAsK) {
  // GIVEN a replay whose view is the teach view moved k columns to the right
  const int k = GetParam();
  // WHEN estimated with hill climbing and with argmax
  for (const auto mode : {ShiftSelection::kHillClimb, ShiftSelection::kArgmax}) {
    const auto shifts = estimatedShifts(k, 1.0, mode);
    // THEN every estimate is exactly k (positive = content to the right = robot left)
    ASSERT_FALSE(shifts.empty());
    for (const int s : shifts) {
      EXPECT_EQ(s, k) << "mode " << toString(mode);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(KMinus10To10, ShiftProperty, testing::Range(-10, 11));

class LightingProperty : public testing::TestWithParam<double> {};

TEST_P(LightingProperty, GainBetweenTeachAndReplayDoesNotChangeTheEstimate) {
  // GIVEN replays with a lighting gain of ×0.5 … ×2
  const double gain = GetParam();
  for (const int k : {-6, 0, 3, 9}) {
    // THEN the estimate is the one without the gain change
    for (const int s : estimatedShifts(k, gain, ShiftSelection::kHillClimb)) {
      EXPECT_EQ(s, k) << "gain " << gain;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Gains, LightingProperty, testing::Values(0.5, 0.7, 1.4, 2.0));

TEST(ShiftProperty, IdenticalReplayGivesZeroWithFullConfidence) {
  const DivsParams p;
  DivsStream stream;
  ASSERT_FALSE(stream.configure(p, kWidth, kHeight).has_value());
  for (const cv::Mat& wide : wideWalk()) {
    stream.push(viewOf(crop(wide, 0, 1.0)));
  }
  ShiftEstimator estimator;
  ASSERT_FALSE(estimator.configure(p.bins, p.correlation_window).has_value());
  std::vector<double> s(static_cast<std::size_t>(estimator.shiftVectorSize()));
  estimator.estimate(stream.changeVector(), stream.changeVector(), s);
  std::vector<int> pairs;
  for (int i = -(p.bins - 1); i <= p.bins - 1; ++i) {
    pairs.push_back(estimator.pairCount(i));
  }
  ShiftSelector selector;
  const ShiftEstimate e = selector.select(s, pairs);
  EXPECT_EQ(e.shift_columns, 0);
  // Every window pair at s = 0 correlates perfectly (1 per pair) unless a window is flat.
  EXPECT_GT(e.confidence, 0.3);
}

}  // namespace
}  // namespace divsnav::core
