#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <random>

#include "divsnav/core/column_remap.h"
#include "divsnav/core/divs_stream.h"
#include "reference.h"
#include "synthetic_corridor.h"

namespace divsnav::core {
namespace {

ImageView viewOf(const cv::Mat& image) {
  return ImageView{image.data, image.cols, image.rows, static_cast<std::ptrdiff_t>(image.step)};
}

std::vector<float> vectorOf(const DivsStream& stream) {
  return {stream.changeVector().begin(), stream.changeVector().end()};
}

TEST(DivsStream, HandComputedSmallStream) {
  // GIVEN 8×4 frames, d = 4 bins (columns 0–1, 2–3, 4–5, 6–7 of rows 0–1), w = 2
  DivsParams stream_params;
  stream_params.window_frames = 2;
  stream_params.bins = 4;
  stream_params.correlation_window = 2;
  DivsStream stream;
  ASSERT_FALSE(stream.configure(stream_params, 8, 4).has_value());
  const cv::Mat f0 = cv::Mat::zeros(4, 8, CV_8UC1);

  // f1: 100 at (r0,c0), (r0,c1), (r1,c5) and, below the upper half, (r3,c2)
  cv::Mat f1 = f0.clone();
  f1.at<std::uint8_t>(0, 0) = 100;
  f1.at<std::uint8_t>(0, 1) = 100;
  f1.at<std::uint8_t>(1, 5) = 100;
  f1.at<std::uint8_t>(3, 2) = 100;
  // f2: f1 plus 50 at (r0,c6)
  cv::Mat f2 = f1.clone();
  f2.at<std::uint8_t>(0, 6) = 50;
  // f4: f2 plus 10 at (r0,c2), 200 at (r1,c1), 10 at (r1,c6)
  cv::Mat f4 = f2.clone();
  f4.at<std::uint8_t>(0, 2) = 10;
  f4.at<std::uint8_t>(1, 1) = 200;
  f4.at<std::uint8_t>(1, 6) = 10;

  // WHEN f0, f1 are pushed THEN one binary image exists, no change vector yet
  EXPECT_FALSE(stream.push(viewOf(f0)));
  EXPECT_FALSE(stream.push(viewOf(f1)));
  EXPECT_EQ(stream.binaryCount(), 1);
  // D1 has 28 zeros and 4 × 100: T = 0, B1 = the four 100s.
  EXPECT_EQ(stream.lastThreshold(), 0);
  // WHEN f2 is pushed: D2 = 50 at (0,6) only, T = 0, B2 = {(0,6)}
  EXPECT_TRUE(stream.push(viewOf(f2)));
  // THEN totals over the 4 bins (columns 0–1, 2–3, 4–5, 6–7): B1 gives 2,0,1,0; B2 0,0,0,1
  EXPECT_EQ(std::vector<std::uint32_t>(stream.binTotals().begin(), stream.binTotals().end()),
            (std::vector<std::uint32_t>{2, 0, 1, 1}));
  EXPECT_EQ(vectorOf(stream), (std::vector<float>{1.0F, 0.0F, 0.5F, 0.5F}));
  // WHEN the robot sees no change (f3 = f2): D3 = 0, B3 = 0 and B1 leaves the window
  EXPECT_TRUE(stream.push(viewOf(f2)));
  EXPECT_EQ(vectorOf(stream), (std::vector<float>{0.0F, 0.0F, 0.0F, 0.5F}));
  // WHEN f4: D4 = 10 ×2, 200 ×1, 29 zeros → Otsu T = 10 (σ² 1193 vs 457 at T = 0), B4 = {(1,1)}
  EXPECT_TRUE(stream.push(viewOf(f4)));
  EXPECT_EQ(stream.lastThreshold(), 10);
  EXPECT_EQ(vectorOf(stream), (std::vector<float>{0.5F, 0.0F, 0.0F, 0.0F}));
}

TEST(DivsStream, NoChangeVectorUntilWBinaryImagesSinceTimeZero) {
  // GIVEN w = 5
  DivsParams p;
  p.window_frames = 5;
  DivsStream stream;
  ASSERT_FALSE(stream.configure(p, 64, 16).has_value());
  std::mt19937 rng(3);
  // THEN w + 1 frames are needed (w differences)
  for (int i = 0; i < 5; ++i) {
    EXPECT_FALSE(stream.push(viewOf(eval::randomImage(rng, 64, 16)))) << i;
  }
  EXPECT_TRUE(stream.push(viewOf(eval::randomImage(rng, 64, 16))));
  // WHEN a time zero is declared THEN the stream starts over
  stream.reset();
  EXPECT_FALSE(stream.ready());
  EXPECT_EQ(stream.binaryCount(), 0);
  for (int i = 0; i < 5; ++i) {
    EXPECT_FALSE(stream.push(viewOf(eval::randomImage(rng, 64, 16)))) << i;
  }
  EXPECT_TRUE(stream.push(viewOf(eval::randomImage(rng, 64, 16))));
}

TEST(DivsStream, EmptyDifferenceGivesAllZeroBinaryImage) {
  // GIVEN a robot whose frames do not change
  DivsParams p;
  p.window_frames = 3;
  DivsStream stream;
  ASSERT_FALSE(stream.configure(p, 100, 20).has_value());
  cv::Mat frame(20, 100, CV_8UC1, cv::Scalar(90));
  for (int i = 0; i < 4; ++i) {
    stream.push(viewOf(frame));
  }
  // THEN the change vector is all zero (B = 0, not B = 1 from a degenerate threshold)
  ASSERT_TRUE(stream.ready());
  for (const float v : stream.changeVector()) {
    EXPECT_EQ(v, 0.0F);
  }
}

TEST(DivsStream, WrongFrameSizeIsRefusedAndCounted) {
  DivsParams p;
  p.window_frames = 2;
  DivsStream stream;
  ASSERT_FALSE(stream.configure(p, 100, 20).has_value());
  cv::Mat small(10, 100, CV_8UC1, cv::Scalar(1));
  EXPECT_FALSE(stream.push(viewOf(small)));
  EXPECT_EQ(stream.binaryCount(), 0);
  // GIVEN a ready stream
  std::mt19937 rng(7);
  for (int i = 0; i < 3; ++i) {
    stream.push(viewOf(eval::randomImage(rng, 100, 20)));
  }
  ASSERT_TRUE(stream.ready());
  const std::vector<ChangeValue> before(stream.changeVector().begin(), stream.changeVector().end());
  // WHEN a frame of another size (or without pixels) arrives
  EXPECT_FALSE(stream.accepts(viewOf(small)));
  // THEN it is refused — push() does not report the stale vector as this frame's — counted,
  // and the stream is unchanged
  EXPECT_FALSE(stream.push(viewOf(small)));
  EXPECT_FALSE(stream.push(ImageView{}));
  EXPECT_EQ(stream.refusedFrames(), 3U);
  EXPECT_TRUE(stream.ready());
  EXPECT_EQ(std::vector<ChangeValue>(stream.changeVector().begin(), stream.changeVector().end()),
            before);
}

struct StreamCase {
  int width;
  int height;
  int w;
  int d;
  OtsuRegion region;
  int downscale;
  bool corridor;
};

// Every case at every SIMD level: the levels must agree with the oracle bit for bit.
class DivsStreamMatchesFromScratch
    : public testing::TestWithParam<std::tuple<StreamCase, SimdLevel>> {};

cv::Mat boxDownscale(const cv::Mat& in, int f) {
  cv::Mat out(in.rows / f, in.cols / f, CV_8UC1);
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      int sum = 0;
      for (int dy = 0; dy < f; ++dy) {
        for (int dx = 0; dx < f; ++dx) {
          sum += in.at<std::uint8_t>(y * f + dy, x * f + dx);
        }
      }
      out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((sum + f * f / 2) / (f * f));
    }
  }
  return out;
}

TEST_P(DivsStreamMatchesFromScratch, BitForBitOverALongStream) {
  // GIVEN a long stream of frames (random, or a corridor walked with noise), at one SIMD level
  const StreamCase c = std::get<0>(GetParam());
  const SimdLevel level = std::get<1>(GetParam());
  if (!simdLevelSupported(level)) {
    GTEST_SKIP() << "this CPU has no " << toString(level);
  }
  DivsParams p;
  p.window_frames = c.w;
  p.bins = c.d;
  p.correlation_window = 2;
  p.otsu_region = c.region;
  p.downscale = c.downscale;
  DivsStream stream;
  ASSERT_FALSE(stream.configure(p, c.width, c.height, /*keep_change_image=*/true).has_value());
  ASSERT_TRUE(stream.setSimdLevel(level));
  std::mt19937 rng(static_cast<std::uint32_t>(c.width * 31 + c.w));
  const eval::CorridorScene scene(11);
  std::deque<cv::Mat> history;  // processed (downscaled) frames, the oracle's input
  for (int k = 0; k < 160; ++k) {
    cv::Mat frame;
    if (c.corridor) {
      frame = scene.render(0.015 * k, 0.0, 0.0, c.width, c.height);
      cv::Mat noise(frame.size(), CV_8UC1);
      cv::randu(noise, 0, 3);
      frame += noise;
    } else {
      frame = eval::randomImage(rng, c.width, c.height);
    }
    // A sub-view with a stride wider than the image exercises stride handling.
    cv::Mat padded(c.height, c.width + 13, CV_8UC1, cv::Scalar(0));
    frame.copyTo(padded(cv::Rect(0, 0, c.width, c.height)));
    const cv::Mat view = padded(cv::Rect(0, 0, c.width, c.height));
    const bool ready = stream.push(viewOf(view));
    history.push_back(c.downscale > 1 ? boxDownscale(frame, c.downscale) : frame);
    if (history.size() > static_cast<std::size_t>(c.w) + 1) {
      history.pop_front();
    }
    ASSERT_EQ(ready, k >= c.w) << k;
    if (!ready) {
      continue;
    }
    // WHEN compared with the from-scratch mean of eqs. 6/8 (OpenCV's absdiff, THRESH_OTSU)
    const auto ref = test::referenceChangeVector(history, c.w, c.d, c.region);
    // THEN totals, vector and change image are identical, bit for bit
    ASSERT_EQ(std::vector<std::uint32_t>(stream.binTotals().begin(), stream.binTotals().end()),
              ref.totals)
        << "frame " << k;
    ASSERT_EQ(std::memcmp(stream.changeVector().data(), ref.vector.data(),
                          ref.vector.size() * sizeof(float)),
              0)
        << "frame " << k;
    cv::Mat counts(stream.height(), stream.width(), CV_8UC1,
                   const_cast<std::uint8_t*>(stream.changeCounts().data()));
    cv::Mat counts32;
    counts.convertTo(counts32, CV_32S);
    ASSERT_EQ(cv::countNonZero(counts32 != ref.counts), 0) << "frame " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, DivsStreamMatchesFromScratch,
    testing::Combine(testing::Values(StreamCase{160, 120, 25, 50, OtsuRegion::kFull, 1, false},
                                     StreamCase{160, 120, 25, 50, OtsuRegion::kUpper, 1, false},
                                     StreamCase{173, 97, 7, 13, OtsuRegion::kFull, 1, false},
                                     StreamCase{320, 240, 25, 50, OtsuRegion::kFull, 1, true},
                                     StreamCase{320, 240, 25, 50, OtsuRegion::kUpper, 1, true},
                                     StreamCase{321, 243, 10, 50, OtsuRegion::kFull, 2, true},
                                     StreamCase{64, 9, 1, 64, OtsuRegion::kFull, 1, false}),
                     testing::Values(SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512)),
    [](const testing::TestParamInfo<std::tuple<StreamCase, SimdLevel>>& param_info) {
      return std::to_string(param_info.index) + "_" + toString(std::get<1>(param_info.param));
    });

TEST(DivsStream, ChangeVectorWithoutChangeImageIsTheSame) {
  // GIVEN a stream keeping the change image (portable kernels; the from-scratch tests check it)
  // and, at every SIMD level this CPU has, one that does not, on frames of several blocks of
  // rows (the lean stream histograms blocks of rows and keeps only the upper half's D), in
  // both Otsu regions
  for (const OtsuRegion region : {OtsuRegion::kFull, OtsuRegion::kUpper}) {
    for (const SimdLevel level : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
      if (!simdLevelSupported(level)) {
        continue;
      }
      DivsParams p;
      p.otsu_region = region;
      DivsStream lean;
      DivsStream full;
      ASSERT_FALSE(lean.configure(p, 200, 101, false).has_value());
      ASSERT_FALSE(full.configure(p, 200, 101, true).has_value());
      ASSERT_TRUE(lean.setSimdLevel(level));
      ASSERT_TRUE(full.setSimdLevel(SimdLevel::kPortable));
      EXPECT_TRUE(lean.changeCounts().empty());
      std::mt19937 rng(5);
      for (int k = 0; k < 60; ++k) {
        const cv::Mat frame = eval::randomImage(rng, 200, 101);
        lean.push(viewOf(frame));
        full.push(viewOf(frame));
        // THEN their thresholds, histograms and change vectors agree at every frame
        ASSERT_EQ(lean.lastThreshold(), full.lastThreshold()) << toString(level) << " " << k;
        ASSERT_EQ(lean.lastHistogram(), full.lastHistogram()) << toString(level) << " " << k;
        ASSERT_EQ(vectorOf(lean), vectorOf(full)) << toString(level) << " " << k;
      }
    }
  }
}

TEST(DivsStream, PushThroughAColumnMapEqualsPushingTheRemappedFrame) {
  // GIVEN column maps that copy, stretch, squeeze and blacken (different every frame), frames
  // with a stride wider than the image, with and without downscale and the change image
  for (const int downscale : {1, 2}) {
    for (const bool keep : {false, true}) {
      DivsParams p;
      p.downscale = downscale;
      DivsStream direct;
      DivsStream fused;
      ASSERT_FALSE(direct.configure(p, 200, 100, keep).has_value());
      ASSERT_FALSE(fused.configure(p, 200, 100, keep).has_value());
      ColumnRemap remap;
      remap.configure(200, 100);
      std::mt19937 rng(9);
      for (int k = 0; k < 40; ++k) {
        std::vector<int> source(200);
        for (int u = 0; u < 200; ++u) {
          // a shift of k % 7 − 3 columns, a squeezed middle, a black band past the edge
          const int shifted = u + k % 7 - 3;
          source[static_cast<std::size_t>(u)] = u > 90 && u < 110 ? 90 + (u - 90) / 2 : shifted;
        }
        ASSERT_TRUE(remap.setMap(source));
        const cv::Mat frame = eval::randomImage(rng, 200, 100);
        cv::Mat padded(100, 213, CV_8UC1, cv::Scalar(0));
        frame.copyTo(padded(cv::Rect(0, 0, 200, 100)));
        const ImageView view = viewOf(padded(cv::Rect(0, 0, 200, 100)));
        // WHEN one stream gets the remapped frame and the other the frame and the map
        const bool a = direct.push(remap.apply(view));
        const bool b = fused.push(view, remap);
        // THEN they agree on everything at every frame
        ASSERT_EQ(a, b) << k;
        ASSERT_EQ(direct.lastHistogram(), fused.lastHistogram()) << downscale << keep << k;
        ASSERT_EQ(vectorOf(direct), vectorOf(fused)) << downscale << keep << k;
        ASSERT_TRUE(std::equal(direct.changeCounts().begin(), direct.changeCounts().end(),
                               fused.changeCounts().begin(), fused.changeCounts().end()));
      }
      // AND a map of another size is refused and counted, the stream unchanged
      ColumnRemap other;
      other.configure(100, 100);
      const auto before = vectorOf(fused);
      const cv::Mat frame = eval::randomImage(rng, 200, 100);
      EXPECT_FALSE(fused.push(viewOf(frame), other));
      EXPECT_EQ(fused.refusedFrames(), 1U);
      EXPECT_EQ(vectorOf(fused), before);
    }
  }
}

TEST(DivsStream, SimdLevelsTheCpuLacksAreRefused) {
  DivsStream stream;
  ASSERT_FALSE(stream.configure(DivsParams{}, 64, 8).has_value());
  EXPECT_EQ(stream.simdLevel(), defaultSimdLevel());
  EXPECT_TRUE(stream.setSimdLevel(SimdLevel::kPortable));
  EXPECT_EQ(stream.simdLevel(), SimdLevel::kPortable);
  for (const SimdLevel level : {SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    // THEN a level is taken exactly when the CPU has it, and a refused one changes nothing
    EXPECT_EQ(stream.setSimdLevel(level), simdLevelSupported(level)) << toString(level);
    if (!simdLevelSupported(level)) {
      EXPECT_NE(stream.simdLevel(), level);
    }
  }
#if !defined(__x86_64__)
  EXPECT_FALSE(simdLevelSupported(SimdLevel::kAvx2));
#endif
  EXPECT_EQ(simdLevelFromString("avx2"), SimdLevel::kAvx2);
  EXPECT_EQ(simdLevelFromString("portable"), SimdLevel::kPortable);
  EXPECT_FALSE(simdLevelFromString("sse9").has_value());
}

struct SampledCase {
  int width;
  int height;
  OtsuRegion region;
  int downscale;
  int step;
};

class SampledChangeImage : public testing::TestWithParam<SampledCase> {};

TEST_P(SampledChangeImage, IsTheFullChangeImageAtTheSampledPixels) {
  // GIVEN a stream keeping the full change image, one keeping it sampled, one keeping neither
  const SampledCase c = GetParam();
  DivsParams p;
  p.window_frames = 7;
  p.bins = 20;
  p.correlation_window = 2;
  p.otsu_region = c.region;
  p.downscale = c.downscale;
  DivsStream full;
  DivsStream sampled;
  DivsStream lean;
  ASSERT_FALSE(full.configure(p, c.width, c.height, true).has_value());
  ASSERT_FALSE(sampled.configure(p, c.width, c.height).has_value());
  ASSERT_FALSE(lean.configure(p, c.width, c.height).has_value());
  sampled.sampleChangeImage(c.step);
  const int sw = (full.width() + c.step - 1) / c.step;
  const int sh = (full.height() + c.step - 1) / c.step;
  ASSERT_EQ(sampled.sampledWidth(), sw);
  ASSERT_EQ(sampled.sampledHeight(), sh);
  ASSERT_EQ(sampled.sampledChangeCounts().size(), static_cast<std::size_t>(sw * sh));
  EXPECT_TRUE(lean.sampledChangeCounts().empty());
  const eval::CorridorScene scene(3);
  std::mt19937 rng(9);
  for (int k = 0; k < 40; ++k) {
    // WHEN the same frames go into all three (a corridor, then random frames, and a repeat)
    const cv::Mat frame = k < 20 ? scene.render(0.02 * k, 0.0, 0.0, c.width, c.height)
                                 : eval::randomImage(rng, c.width, c.height);
    full.push(viewOf(frame));
    sampled.push(viewOf(frame));
    lean.push(viewOf(frame));
    if (k == 30) {
      full.push(viewOf(frame));  // an all-zero difference: B = 0 everywhere
      sampled.push(viewOf(frame));
      lean.push(viewOf(frame));
    }
    // THEN the sampled counts are the full counts at rows and columns 0, step, 2·step, …
    for (int y = 0; y < sh; ++y) {
      for (int x = 0; x < sw; ++x) {
        ASSERT_EQ(
            sampled.sampledChangeCounts()[static_cast<std::size_t>(y * sw + x)],
            full.changeCounts()[static_cast<std::size_t>(y * c.step * full.width() + x * c.step)])
            << "frame " << k << " at " << x << "," << y;
      }
    }
    // AND sampling changes nothing of the method: the change vectors agree
    ASSERT_EQ(vectorOf(sampled), vectorOf(lean)) << k;
  }
  // AND a time zero clears the sampled image as well
  sampled.reset();
  for (const std::uint8_t v : sampled.sampledChangeCounts()) {
    ASSERT_EQ(v, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, SampledChangeImage,
                         testing::Values(SampledCase{160, 120, OtsuRegion::kFull, 1, 4},
                                         SampledCase{160, 120, OtsuRegion::kUpper, 1, 4},
                                         SampledCase{173, 97, OtsuRegion::kUpper, 1, 3},
                                         SampledCase{322, 242, OtsuRegion::kFull, 2, 8},
                                         SampledCase{64, 48, OtsuRegion::kFull, 1, 1}));

}  // namespace
}  // namespace divsnav::core
