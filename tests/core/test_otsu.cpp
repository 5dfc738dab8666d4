#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "divsnav/core/otsu.h"
#include "synthetic_corridor.h"

namespace divsnav::core {
namespace {

Histogram256 histogramOf(const cv::Mat& image) {
  Histogram256 h{};
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      ++h[image.at<std::uint8_t>(y, x)];
    }
  }
  return h;
}

double opencvOtsu(const cv::Mat& image) {
  cv::Mat ignored;
  return cv::threshold(image, ignored, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
}

TEST(Otsu, TwoSpikesSplitAtTheLowerOne) {
  // GIVEN half the pixels at level 10 and half at 200
  Histogram256 h{};
  h[10] = 50;
  h[200] = 50;
  // THEN every split between them has the same between-class variance and the first, T = 10,
  // wins: B = [D > 10] picks exactly the 200s
  EXPECT_EQ(otsuThreshold(h), 10);
}

TEST(Otsu, HandComputedThreeLevels) {
  // GIVEN levels 0 (×2), 1 (×1), 4 (×1): mean 1.25
  Histogram256 h{};
  h[0] = 2;
  h[1] = 1;
  h[4] = 1;
  // T = 0: q1 = .5, μ1 = 0, μ2 = 2.5 → σ² = .25·6.25 = 1.5625
  // T = 1: q1 = .75, μ1 = 1/3, μ2 = 4 → σ² = .1875·13.44 = 2.52  (the maximum)
  EXPECT_EQ(otsuThreshold(h), 1);
}

TEST(Otsu, DegenerateHistogramsGiveZero) {
  Histogram256 empty{};
  EXPECT_EQ(otsuThreshold(empty), 0);
  Histogram256 single{};
  single[77] = 1000;
  EXPECT_EQ(otsuThreshold(single), 0);
}

TEST(Otsu, EqualsOpenCvOnRandomImages) {
  // GIVEN many random images of varied statistics and sizes
  std::mt19937 rng(1234);
  for (int i = 0; i < 300; ++i) {
    const int w = 8 + static_cast<int>(rng() % 200);
    const int h = 4 + static_cast<int>(rng() % 120);
    const cv::Mat image = eval::randomImage(rng, w, h);
    // THEN our threshold is OpenCV's THRESH_OTSU threshold
    ASSERT_EQ(otsuThreshold(histogramOf(image)), static_cast<int>(opencvOtsu(image)))
        << "image " << i << " " << w << "x" << h;
  }
}

TEST(Otsu, EqualsOpenCvOnRealLookingDifferenceImages) {
  // GIVEN difference images of a corridor walked forward (full frame and the upper half)
  const eval::CorridorScene scene(7);
  cv::Mat previous = scene.render(0.0, 0.0, 0.0, 320, 240);
  for (int k = 1; k <= 30; ++k) {
    const cv::Mat current = scene.render(0.015 * k, 0.0, 0.0, 320, 240);
    cv::Mat d;
    cv::absdiff(previous, current, d);
    ASSERT_EQ(otsuThreshold(histogramOf(d)), static_cast<int>(opencvOtsu(d))) << k;
    const cv::Mat upper = d.rowRange(0, d.rows / 2);
    ASSERT_EQ(otsuThreshold(histogramOf(upper)), static_cast<int>(opencvOtsu(upper))) << k;
    previous = current;
  }
}

}  // namespace
}  // namespace divsnav::core
