// The start view and its comparison (issue 13), on synthetic pictures: a pinhole camera inside
// a textured cylinder, so that turning the camera by X degrees moves the texture by X degrees.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "divsnav/nav/start_view.h"

namespace divsnav::nav {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr double kHfov_deg = 60.0;

/// A 360° panorama: grey as a sum of products of sinusoids in azimuth (whole periods around
/// the circle) and in image row, from a seed.
class Panorama {
 public:
  explicit Panorama(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (auto& w : waves_) {
      w = Wave{std::floor(4.0 + 40.0 * u(rng)), 1.0 + 8.0 * u(rng), 2.0 * kPi * u(rng),
               2.0 * kPi * u(rng), 8.0 + 12.0 * u(rng)};
    }
  }
  /// The camera's frame with its optical axis at azimuth \a heading_deg (+ = left).
  [[nodiscard]] std::vector<std::uint8_t> frame(double heading_deg) const {
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(kWidth) * kHeight);
    const double focal = 0.5 * kWidth / std::tan(0.5 * kHfov_deg * kPi / 180.0);
    for (int x = 0; x < kWidth; ++x) {
      // Column x looks at azimuth heading − atan((x + 0.5 − cx) / f) (image right = world right).
      const double azimuth_rad =
          (heading_deg * kPi / 180.0) - std::atan((x + 0.5 - 0.5 * kWidth) / focal);
      std::array<double, kWaves> column{};
      for (std::size_t k = 0; k < kWaves; ++k) {
        column[k] = std::sin(waves_[k].cycles_around * azimuth_rad + waves_[k].phase);
      }
      for (int y = 0; y < kHeight; ++y) {
        double g = 128.0;
        for (std::size_t k = 0; k < kWaves; ++k) {
          const Wave& w = waves_[k];
          g += w.amplitude * column[k] *
               std::sin(2.0 * kPi * w.cycles_down * y / kHeight + w.row_phase);
        }
        pixels[static_cast<std::size_t>(y) * kWidth + static_cast<std::size_t>(x)] =
            static_cast<std::uint8_t>(std::clamp(g, 0.0, 255.0));
      }
    }
    return pixels;
  }

 private:
  static constexpr std::size_t kWaves = 12;
  struct Wave {
    double cycles_around;  // whole periods in 360°
    double cycles_down;    // periods over the image height
    double phase;
    double row_phase;
    double amplitude;  // grey levels
  };
  std::array<Wave, kWaves> waves_{};
};

StartView viewOf(const std::vector<std::uint8_t>& pixels) {
  StartView v;
  const core::ImageView image{pixels.data(), kWidth, kHeight, kWidth};
  EXPECT_TRUE(makeStartView(image, kHfov_deg, 7, v));
  return v;
}

TEST(StartView, IsTheFramesMeanPerAzimuthCell) {
  // GIVEN a frame of one grey level
  const std::vector<std::uint8_t> grey(static_cast<std::size_t>(kWidth) * kHeight, 77);
  // WHEN it becomes a start view
  const StartView v = viewOf(grey);
  // THEN it is valid, every cell has that level, and it carries the time and field of view
  ASSERT_TRUE(v.valid());
  EXPECT_EQ(v.timestamp_ns, 7);
  EXPECT_DOUBLE_EQ(v.hfov_deg, kHfov_deg);
  for (const std::uint8_t p : v.pixels) {
    ASSERT_EQ(p, 77);
  }
}

TEST(StartView, RefusesFramesItCannotSummarise) {
  StartView v;
  const std::vector<std::uint8_t> small(32 * 24, 0);
  EXPECT_FALSE(makeStartView(core::ImageView{small.data(), 32, 24, 32}, kHfov_deg, 0, v));
  EXPECT_FALSE(makeStartView(core::ImageView{}, kHfov_deg, 0, v));
  const std::vector<std::uint8_t> frame(static_cast<std::size_t>(kWidth) * kHeight, 0);
  EXPECT_FALSE(makeStartView(core::ImageView{frame.data(), kWidth, kHeight, kWidth}, 0.0, 0, v));
  EXPECT_FALSE(v.valid());
}

TEST(StartView, TheSameViewMatchesWithNoOffset) {
  // GIVEN the start view and the same picture again
  const Panorama world(1);
  const StartView start = viewOf(world.frame(0.0));
  // WHEN they are compared
  const StartMatch m = matchStartView(start, viewOf(world.frame(0.0)), 30.0);
  // THEN they match perfectly at no offset, and the start is accepted
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.score, 1.0, 1e-9);
  EXPECT_NEAR(m.heading_offset_deg, 0.0, 0.05);
  EXPECT_FALSE(startRefusal(m, StartCheckParams{}).has_value());
}

TEST(StartView, ATurnedViewGivesTheTurnAsItsOffset) {
  const Panorama world(2);
  const StartView start = viewOf(world.frame(0.0));
  const StartCheckParams params;
  for (const double turn_deg : {-25.0, -12.5, -7.0, -2.0, 1.0, 4.5, 10.0, 17.0, 25.0}) {
    // GIVEN the camera turned left by turn_deg (right when negative)
    // WHEN its view is compared with the start's
    const StartMatch m = matchStartView(start, viewOf(world.frame(turn_deg)), params.search_deg);
    // THEN the offset is the turn, within a fifth of a view column (0.94°), and the score high
    ASSERT_TRUE(m.valid);
    EXPECT_NEAR(m.heading_offset_deg, turn_deg, 0.3) << turn_deg;
    EXPECT_GT(m.score, 0.9) << turn_deg;
    // AND it starts up to max_heading, and is refused beyond, naming the offset and the side
    const auto refusal = startRefusal(m, params);
    if (std::abs(turn_deg) <= params.max_heading_deg - 0.5) {
      EXPECT_FALSE(refusal.has_value()) << turn_deg << ": " << *refusal;
    } else {
      ASSERT_TRUE(refusal.has_value()) << turn_deg;
      EXPECT_EQ(*refusal, std::string("heading 25\u00b0 ") + (turn_deg > 0 ? "left" : "right") +
                              " of the route's start (at most 20\u00b0)");
    }
  }
}

TEST(StartView, AnUnrelatedViewIsRefused) {
  // GIVEN the start view of one place and the view of another
  const StartView start = viewOf(Panorama(3).frame(0.0));
  for (unsigned seed = 10; seed < 16; ++seed) {
    const StartMatch m = matchStartView(start, viewOf(Panorama(seed).frame(0.0)), 30.0);
    // THEN the best match is poor and the start is refused with the score in its reason
    ASSERT_TRUE(m.valid);
    EXPECT_LT(m.score, 0.6) << seed;
    const auto refusal = startRefusal(m, StartCheckParams{});
    ASSERT_TRUE(refusal.has_value());
    EXPECT_EQ(refusal->rfind("not at the route's start: the view matches at best ", 0), 0u)
        << *refusal;
    EXPECT_NE(refusal->find("(needs 0.85)"), std::string::npos) << *refusal;
  }
}

TEST(StartView, ABlankCameraOrAMissingViewCannotBeChecked) {
  const StartView start = viewOf(Panorama(4).frame(0.0));
  const std::vector<std::uint8_t> black(static_cast<std::size_t>(kWidth) * kHeight, 3);
  StartMatch m = matchStartView(start, viewOf(black), 30.0);
  EXPECT_FALSE(m.valid);
  EXPECT_EQ(startRefusal(m, StartCheckParams{}).value_or(""),
            "cannot check the start: the camera's view is blank (covered, dark or stalled)");
  m = matchStartView(start, StartView{}, 30.0);
  EXPECT_FALSE(m.valid);
  EXPECT_TRUE(startRefusal(m, StartCheckParams{}).has_value());
  StartView other_lens = viewOf(Panorama(4).frame(0.0));
  other_lens.hfov_deg = 90.0;
  EXPECT_FALSE(matchStartView(start, other_lens, 30.0).valid);
}

TEST(StartCheckParams, DefaultsAreValidAndRangesAreChecked) {
  StartCheckParams p;
  EXPECT_FALSE(validate(p, 60.0).has_value());
  p.min_score = 1.5;
  EXPECT_EQ(validate(p, 60.0).value_or(""), "start_check.min_score = 1.5 is outside [-1, 1] ");
  p = StartCheckParams{};
  p.max_heading_deg = 35.0;
  EXPECT_EQ(validate(p, 60.0).value_or(""),
            "start_check.search must be at least start_check.max_heading");
  p = StartCheckParams{};
  EXPECT_TRUE(validate(p, 50.0).has_value());  // search 30 > half of 50
  p = StartCheckParams{};
  p.views = 4;
  EXPECT_EQ(validate(p, 60.0).value_or(""),
            "start_check.views = 4 must be odd (the median of an odd number of views)");
  p.views = 17;
  EXPECT_EQ(validate(p, 60.0).value_or(""), "start_check.views = 17 is outside [1, 15] ");
  p.views = 15;
  p.view_interval_s = 0.2;
  EXPECT_FALSE(validate(p, 60.0).has_value());  // 2.8 s
  p.view_interval_s = 0.25;
  EXPECT_EQ(validate(p, 60.0).value_or(""),
            "start_check.views = 15 at view_interval 0.25 s would take more than 3 s (divsd "
            "answers no other request meanwhile)");
}

TEST(StartView, TheMedianOfFiveViewsLosesWhatCrossedTwoOfThem) {
  // GIVEN five views of a standing camera, a dark figure in front of it in two of them, at
  // two places, and in a third a bright one
  const Panorama world(11);
  const std::vector<std::uint8_t> clear = world.frame(0.0);
  std::vector<std::vector<std::uint8_t>> frames(5, clear);
  const auto figure = [&](std::vector<std::uint8_t>& f, int x0, std::uint8_t grey) {
    for (int y = 100; y < 480; ++y) {
      for (int x = x0; x < x0 + 120; ++x) {
        f[static_cast<std::size_t>(y) * kWidth + static_cast<std::size_t>(x)] = grey;
      }
    }
  };
  figure(frames[1], 100, 20);
  figure(frames[3], 160, 20);
  figure(frames[4], 400, 250);
  std::vector<StartView> views;
  for (const auto& f : frames) {
    views.push_back(viewOf(f));
  }
  // WHEN combined
  StartView median;
  ASSERT_TRUE(medianStartView(views, median));
  // THEN it is the clear view, pixel for pixel, with the views' field of view and the last
  // timestamp
  const StartView expected = viewOf(clear);
  EXPECT_EQ(median.pixels, expected.pixels);
  EXPECT_EQ(median.hfov_deg, kHfov_deg);
  EXPECT_EQ(median.timestamp_ns, views.back().timestamp_ns);
  // AND it matches the start where the view with the figure in it scores less
  const StartCheckParams params;
  EXPECT_GT(matchStartView(expected, median, params.search_deg).score, 0.99);
  EXPECT_LT(matchStartView(expected, views[1], params.search_deg).score,
            matchStartView(expected, median, params.search_deg).score - 0.05);
}

TEST(StartView, TheMedianNeedsAnOddNumberOfValidViewsOfOneFieldOfView) {
  const Panorama world(12);
  const StartView v = viewOf(world.frame(0.0));
  StartView out;
  out.timestamp_ns = 99;
  EXPECT_FALSE(medianStartView(std::vector<StartView>{}, out));
  EXPECT_FALSE(medianStartView(std::vector<StartView>(2, v), out));
  EXPECT_FALSE(medianStartView(std::vector<StartView>(kMaxMedianViews + 2, v), out));
  std::vector<StartView> mixed(3, v);
  mixed[1].hfov_deg = 50.0;
  EXPECT_FALSE(medianStartView(mixed, out));
  std::vector<StartView> with_empty(3, v);
  with_empty[2] = StartView{};
  EXPECT_FALSE(medianStartView(with_empty, out));
  EXPECT_EQ(out.timestamp_ns, 99);  // untouched
  ASSERT_TRUE(medianStartView(std::vector<StartView>(1, v), out));
  EXPECT_EQ(out.pixels, v.pixels);
  ASSERT_TRUE(medianStartView(std::vector<StartView>(kMaxMedianViews, v), out));
  EXPECT_EQ(out.pixels, v.pixels);
}

TEST(StartCheckParams, MoreViewsAreTakenOnlyWhenTheFirstDoesNotReachMinScore) {
  StartCheckParams params;
  StartMatch first;
  EXPECT_TRUE(startCheckWantsMoreViews(first, params));  // no comparison
  first.valid = true;
  first.score = params.min_score - 0.01;
  EXPECT_TRUE(startCheckWantsMoreViews(first, params));
  first.score = params.min_score;
  EXPECT_FALSE(startCheckWantsMoreViews(first, params));
  first.score = params.min_score - 0.5;
  params.views = 1;
  EXPECT_FALSE(startCheckWantsMoreViews(first, params));
}

}  // namespace
}  // namespace divsnav::nav
