#include <gtest/gtest.h>

#include <vector>

#include "divsnav/core/frame_selector.h"

namespace divsnav::core {
namespace {

std::vector<int> selectedIndices(FrameSelector& selector, const std::vector<double>& distances) {
  std::vector<int> selected;
  for (int i = 0; i < static_cast<int>(distances.size()); ++i) {
    if (selector.offer(distances[static_cast<std::size_t>(i)])) {
      selected.push_back(i);
    }
  }
  return selected;
}

TEST(FrameSelector, SelectsEveryQMetresOfTravel) {
  // GIVEN q = 1.5 cm and frames every 1 cm of travel
  FrameSelector selector(0.015);
  const std::vector<double> d = {0.00, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08};
  // WHEN offered
  // THEN the first frame (eq. 1) and then (eq. 14) each frame ≥ 1.5 cm past the last
  // selected one: 0 → 2 cm → 4 cm → 6 cm → 8 cm
  EXPECT_EQ(selectedIndices(selector, d), (std::vector<int>{0, 2, 4, 6, 8}));
}

TEST(FrameSelector, ExactlyQIsEnough) {
  FrameSelector selector(0.5);
  EXPECT_EQ(selectedIndices(selector, {0.0, 0.25, 0.75, 1.0, 1.25, 1.5}),
            (std::vector<int>{0, 2, 4}));
}

TEST(FrameSelector, StationaryFramesAreNeverSelected) {
  // GIVEN a robot that stops after travelling well past q and then moves on
  FrameSelector selector(0.015);
  const std::vector<double> d = {0.0, 0.0, 0.0, 0.02, 0.02, 0.02, 0.02, 0.10, 0.10, 0.11};
  // THEN after the first frame only frames q past the last selected one are taken, never a
  // repeat while standing: 0, 0.02, 0.10 (0.11 is only 1 cm on)
  EXPECT_EQ(selectedIndices(selector, d), (std::vector<int>{0, 3, 7}));
}

TEST(FrameSelector, ResetStartsANewTimeZero) {
  FrameSelector selector(0.015);
  EXPECT_TRUE(selector.offer(0.0));
  EXPECT_FALSE(selector.offer(0.01));
  EXPECT_TRUE(selector.offer(0.02));
  // WHEN reset THEN the next frame is selected whatever the distance, then q applies again
  selector.reset();
  EXPECT_TRUE(selector.offer(0.021));
  EXPECT_FALSE(selector.offer(0.03));
  EXPECT_TRUE(selector.offer(0.04));
  EXPECT_DOUBLE_EQ(selector.lastSelectedDistance(), 0.04);
}

}  // namespace
}  // namespace divsnav::core
