// Ground profile geometry and configuration, the ground comparison on hand-made vectors, and
// the 16-bit change-vector codec.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "divsnav/core/change_vector_codec.h"
#include "divsnav/core/ground_lateral_estimator.h"
#include "divsnav/core/ground_profile.h"

namespace divsnav::core {
namespace {

TEST(GroundProfile, GridRowsSeeTheFloorOutToFarM) {
  // GIVEN the defaults' camera (a 640×480, 60° camera 0.5 m above the floor, level) with the
  // grid sampling the frame itself
  GroundParams full;
  full.downscale = 1;
  GroundProfile profile;
  ASSERT_FALSE(profile.configure(full, DivsParams{}, 640, 480).has_value());
  // THEN every second row from the bottom out to 6 m is a grid row: the bottom row (centre
  // 239.5 px below the middle) sees the floor at h·f/239.5 = 1.16 m, 6 m is h·f/6 = 46 px below
  const double f = 320.0 / std::tan(30.0 * 3.14159265358979 / 180.0);
  EXPECT_EQ(profile.gridHeight(), static_cast<int>((239.5 - 0.5 * f / 6.0) / 2.0) + 1);
  EXPECT_EQ(profile.gridWidth(), 2 * GroundParams{}.bins);
  EXPECT_DOUBLE_EQ(profile.binWidth_m(), 1.6 / 32);
  // AND the look-ahead distance X_g is the mean row distance, between the nearest and 6 m
  EXPECT_GT(profile.effectiveDistance_m(), 0.5 * f / 239.5);
  EXPECT_LT(profile.effectiveDistance_m(), 6.0);

  // WHEN the grid samples the frame box-downscaled by 2 (a 320×240 source, focal length f/2)
  GroundParams halved;
  halved.downscale = 2;
  GroundProfile coarse;
  ASSERT_FALSE(coarse.configure(halved, DivsParams{}, 640, 480).has_value());
  // THEN its rows are every second source row (every fourth of the frame's): the bottom one
  // 119.5 source pixels below the middle, out to h·(f/2)/6 = 23 below; the bins are the same
  EXPECT_EQ(coarse.gridHeight(), static_cast<int>((119.5 - 0.5 * 0.5 * f / 6.0) / 2.0) + 1);
  EXPECT_EQ(coarse.gridWidth(), 2 * GroundParams{}.bins);
  EXPECT_NEAR(coarse.rowDistances_m().back(), 0.5 * 0.5 * f / 119.5, 1e-12);
  EXPECT_NEAR(profile.rowDistances_m().back(), 0.5 * f / 239.5, 1e-12);
}

// \a frames textured frames of \a width × \a height (every level, fine detail), a fixed sequence.
std::vector<std::vector<std::uint8_t>> texturedFrames(int frames, int width, int height) {
  std::vector<std::vector<std::uint8_t>> out;
  std::uint32_t state = 777;
  for (int k = 0; k < frames; ++k) {
    std::vector<std::uint8_t> frame(static_cast<std::size_t>(width) *
                                    static_cast<std::size_t>(height));
    for (auto& p : frame) {
      state = state * 1664525U + 1013904223U;
      p = static_cast<std::uint8_t>(state >> 24);
    }
    out.push_back(frame);
  }
  return out;
}

TEST(GroundProfile, ADownscaledSourceIsTheFramesBoxMean) {
  // GIVEN textured 640×480 frames, and the same frames box-downscaled by 2 here: each pixel the
  // mean of its 2 × 2, rounded half up
  const auto frames = texturedFrames(4, 640, 480);
  std::vector<std::vector<std::uint8_t>> halves;
  for (const auto& frame : frames) {
    std::vector<std::uint8_t> half(320 * 240);
    for (int y = 0; y < 240; ++y) {
      for (int x = 0; x < 320; ++x) {
        const auto at = [&](int dy, int dx) {
          return static_cast<int>(frame[static_cast<std::size_t>((2 * y + dy) * 640 + 2 * x + dx)]);
        };
        half[static_cast<std::size_t>(y * 320 + x)] =
            static_cast<std::uint8_t>((at(0, 0) + at(0, 1) + at(1, 0) + at(1, 1) + 2) / 4);
      }
    }
    halves.push_back(half);
  }
  // AND a profile that downscales the 640×480 frames itself, and one given the 320×240 ones
  GroundParams halved;
  halved.downscale = 2;
  GroundParams full;
  full.downscale = 1;
  GroundProfile downscaling;
  ASSERT_FALSE(downscaling.configure(halved, DivsParams{}, 640, 480).has_value());
  GroundProfile given;
  ASSERT_FALSE(given.configure(full, DivsParams{}, 320, 240).has_value());
  ASSERT_EQ(downscaling.gridHeight(), given.gridHeight());
  // WHEN both see the same frames with the robot yawing a little differently each frame
  for (int k = 0; k < 40; ++k) {
    const auto i = static_cast<std::size_t>(k % 4);
    const double yaw_rad = 0.004 * ((k % 9) - 4);
    const bool a = downscaling.push(ImageView{frames[i].data(), 640, 480, 640}, yaw_rad);
    const bool b = given.push(ImageView{halves[i].data(), 320, 240, 320}, yaw_rad);
    // THEN they sample the very same grid, and give the same vectors and look-ahead distance
    ASSERT_EQ(a, b) << "frame " << k;
    ASSERT_TRUE(
        std::equal(downscaling.grid().begin(), downscaling.grid().end(), given.grid().begin()))
        << "frame " << k;
    if (a) {
      ASSERT_TRUE(std::equal(downscaling.vector().begin(), downscaling.vector().end(),
                             given.vector().begin()))
          << "frame " << k;
      EXPECT_EQ(downscaling.effectiveDistance_m(), given.effectiveDistance_m());
    }
  }
  // AND a frame of the source's size is refused by the downscaling profile (not its frame)
  EXPECT_FALSE(downscaling.push(ImageView{halves[0].data(), 320, 240, 320}, 0.0));
}

TEST(GroundProfile, RefusesGeometriesWithoutFloorAndBadParameters) {
  GroundProfile profile;
  GroundParams up;
  up.camera_pitch_deg = -40.0;  // looking up: the frame holds no floor within 6 m
  EXPECT_TRUE(profile.configure(up, DivsParams{}, 640, 480).has_value());
  GroundParams narrow;
  narrow.bins = 4;  // not more than e = 5
  EXPECT_TRUE(profile.configure(narrow, DivsParams{}, 640, 480).has_value());
  GroundParams nan;
  nan.camera_height_m = std::nan("");
  EXPECT_TRUE(validate(nan).has_value());
  // AND a downscale of the source outside 1 … 4, or one that leaves less than 2 × 2 pixels
  for (const int factor : {0, 5}) {
    GroundParams bad;
    bad.downscale = factor;
    const auto error = validate(bad);
    ASSERT_TRUE(error.has_value()) << factor;
    EXPECT_NE(error->find("ground_downscale"), std::string::npos) << *error;
  }
  GroundParams by4;
  by4.downscale = 4;
  const auto tiny = profile.configure(by4, DivsParams{}, 7, 480);
  ASSERT_TRUE(tiny.has_value());
  EXPECT_NE(tiny->find("ground_downscale 4"), std::string::npos) << *tiny;
  // AND bins = 0 switches the profile off without error; frames are then ignored
  GroundParams off;
  off.bins = 0;
  ASSERT_FALSE(profile.configure(off, DivsParams{}, 640, 480).has_value());
  EXPECT_FALSE(profile.enabled());
  std::vector<std::uint8_t> frame(640 * 480, 7);
  EXPECT_FALSE(profile.push(ImageView{frame.data(), 640, 480, 640}, 0.0));
}

TEST(GroundProfile, RowsLookingPastTheVerticalAreNotUsed) {
  // GIVEN a very wide camera pitched 60° down: its lower rows look past the vertical, where
  // h / tan(depression) is a negative distance
  GroundParams steep;
  steep.downscale = 1;  // rows of the frame itself
  steep.camera_pitch_deg = 60.0;
  steep.camera_hfov_deg = 170.0;
  GroundProfile profile;
  ASSERT_FALSE(profile.configure(steep, DivsParams{}, 640, 480).has_value());
  // THEN the grid holds exactly the rows that see the floor ahead within 6 m, far first
  const double f = 320.0 / std::tan(85.0 * 3.14159265358979 / 180.0);
  int rows = 0;
  for (int v = 479; v >= 0; v -= 2) {
    const double depression = std::atan((v + 0.5 - 240.0) / f) + 60.0 * 3.14159265358979 / 180.0;
    if (depression > 1e-3 && depression < 0.5 * 3.14159265358979 - 1e-3 &&
        0.5 / std::tan(depression) <= 6.0) {
      ++rows;
    }
  }
  EXPECT_EQ(profile.gridHeight(), rows);
  ASSERT_EQ(profile.rowDistances_m().size(), static_cast<std::size_t>(rows));
  for (std::size_t r = 1; r < profile.rowDistances_m().size(); ++r) {
    EXPECT_GT(profile.rowDistances_m()[r], 0.0);
    EXPECT_LT(profile.rowDistances_m()[r], profile.rowDistances_m()[r - 1]);
  }
  EXPECT_GT(profile.effectiveDistance_m(), 0.0);
  // AND frames are sampled without touching memory outside them (the sanitizer build checks)
  std::vector<std::uint8_t> frame(640 * 480, 90);
  EXPECT_FALSE(profile.push(ImageView{frame.data(), 640, 480, 640}, 0.1));
  // AND the farthest rows are sampled too, though the rows below them that look past the
  // vertical are not grid rows: a uniform frame gives their middle cells its value (a cell that
  // was never sampled stays 0)
  EXPECT_FALSE(profile.push(ImageView{frame.data(), 640, 480, 640}, 0.0));
  const auto width = static_cast<std::size_t>(profile.gridWidth());
  for (const std::size_t row : {std::size_t{0}, std::size_t{1}}) {
    for (std::size_t c = width / 2 - 4; c < width / 2 + 4; ++c) {
      EXPECT_EQ(profile.grid()[row * width + c], 90) << "grid row " << row << ", cell " << c;
    }
  }
}

TEST(GroundProfile, DistancesAreFromTheTurningCentre) {
  // GIVEN the default camera and the same camera 0.15 m ahead of the robot's turning centre
  GroundProfile centred;
  ASSERT_FALSE(centred.configure(GroundParams{}, DivsParams{}, 640, 480).has_value());
  GroundParams ahead_params;
  ahead_params.camera_forward_m = 0.15;
  GroundProfile ahead;
  ASSERT_FALSE(ahead.configure(ahead_params, DivsParams{}, 640, 480).has_value());
  // THEN the same rows are 0.15 m farther from the centre, and so is the look-ahead point
  ASSERT_EQ(ahead.gridHeight(), centred.gridHeight());
  for (std::size_t r = 0; r < ahead.rowDistances_m().size(); ++r) {
    EXPECT_DOUBLE_EQ(ahead.rowDistances_m()[r], centred.rowDistances_m()[r] + 0.15);
  }
  EXPECT_NEAR(ahead.effectiveDistance_m(), centred.effectiveDistance_m() + 0.15, 1e-12);
}

TEST(GroundProfile, AYawingCameraCreatesNoChangeAtTheEdgeOfTheVisibleFloor) {
  // GIVEN a uniform floor, so that only the edge of the visible floor could ever change
  GroundProfile profile;
  ASSERT_FALSE(profile.configure(GroundParams{}, DivsParams{}, 640, 480).has_value());
  std::vector<std::uint8_t> frame(640 * 480, 128);
  const ImageView view{frame.data(), 640, 480, 640};
  // WHEN the robot swings ±4° from frame to frame (the edge moves across grid cells, both ways)
  for (int k = 0; k <= DivsParams{}.window_frames; ++k) {
    (void)profile.push(view, (k % 2 == 0 ? 4.0 : -4.0) * 3.14159265358979 / 180.0);
  }
  // THEN the stream is ready and saw no change at all: cells that left the frame kept a value
  ASSERT_TRUE(profile.ready());
  for (const ChangeValue v : profile.vector()) {
    EXPECT_EQ(v, 0.0F);
  }
  // AND after a time zero the edge is where the frame puts it again: a level camera's cells
  // that were outside only while yawed are sampled again
  profile.reset();
  (void)profile.push(view, 0.0);
  const auto grid = profile.grid();
  const int width = profile.gridWidth();
  const int bottom = profile.gridHeight() - 1;
  int inside = 0;
  for (int c = 0; c < width; ++c) {
    inside += grid[static_cast<std::size_t>(bottom * width + c)] == 128 ? 1 : 0;
  }
  // the nearest row, 1.16 m ahead, spans ±0.67 m of the grid's ±0.8 m: about 54 of 64 cells
  EXPECT_GT(inside, 48);
}

TEST(GroundProfile, StartsAtTheWidestLevelThisCpuRuns) {
  // GIVEN this CPU's levels
  const SimdLevel widest = widestSimdLevel();
  ASSERT_TRUE(simdLevelSupported(widest));
  if (simdLevelSupported(SimdLevel::kAvx512)) {
    EXPECT_EQ(widest, SimdLevel::kAvx512);
  }
  // WHEN a ground profile is made and configured THEN it runs at the widest (the stream's
  // default may be narrower), and a level set before configure() is kept
  GroundProfile ground;
  EXPECT_EQ(ground.simdLevel(), widest);
  ASSERT_FALSE(ground.configure(GroundParams{}, DivsParams{}, 640, 480).has_value());
  EXPECT_EQ(ground.simdLevel(), widest);
  GroundProfile portable;
  ASSERT_TRUE(portable.setSimdLevel(SimdLevel::kPortable));
  ASSERT_FALSE(portable.configure(GroundParams{}, DivsParams{}, 640, 480).has_value());
  EXPECT_EQ(portable.simdLevel(), SimdLevel::kPortable);
}

TEST(GroundProfile, EverySimdLevelSamplesTheSameGrid) {
  // GIVEN textured frames (every level, fine detail) in a buffer whose rows are longer than the
  // frame's, and a robot yawing differently each frame — a little, so that footprints of every
  // width and position occur up to the frame's right edge, and up to 8.6°, so that one grid
  // row's cells lie on many image rows — with the default grid and with a grid of few wide bins
  // (footprints of 160 columns near the robot, wider than 16-bit running sums can add; the third
  // frame is bright enough that such a sum would overflow)
  constexpr int kStride = 704;
  std::vector<std::vector<std::uint8_t>> frames;
  std::uint32_t state = 12345;
  for (int k = 0; k < 3; ++k) {
    std::vector<std::uint8_t> frame(static_cast<std::size_t>(kStride) * 480);
    for (auto& p : frame) {
      state = state * 1664525U + 1013904223U;
      p = static_cast<std::uint8_t>(k < 2 ? state >> 24 : 200 + (state >> 24) % 56);
    }
    frames.push_back(frame);
  }
  GroundParams full;
  full.downscale = 1;
  GroundParams wide;
  wide.bins = 6;
  wide.half_width_m = 1.0;
  wide.downscale = 1;
  // (and the source downscaled: by 2, the fast form; by 3, the general one)
  GroundParams halved;
  halved.downscale = 2;
  GroundParams third;
  third.downscale = 3;
  for (const GroundParams& params : {full, wide, halved, third}) {
    for (const double yaw_step_rad : {0.002, 0.03}) {
      GroundProfile portable;
      ASSERT_FALSE(portable.configure(params, DivsParams{}, 640, 480).has_value());
      ASSERT_TRUE(portable.setSimdLevel(SimdLevel::kPortable));
      for (const SimdLevel level : {SimdLevel::kAvx2, SimdLevel::kAvx512}) {
        if (!simdLevelSupported(level)) {
          continue;
        }
        GroundProfile fast;
        ASSERT_FALSE(fast.configure(params, DivsParams{}, 640, 480).has_value());
        ASSERT_TRUE(fast.setSimdLevel(level));
        portable.reset();
        for (int k = 0; k < 40; ++k) {
          const ImageView view{frames[static_cast<std::size_t>(k % 3)].data(), 640, 480, kStride};
          const double yaw_rad = yaw_step_rad * ((k % 11) - 5);
          const bool a = portable.push(view, yaw_rad);
          const bool b = fast.push(view, yaw_rad);
          // THEN grid, readiness and vector are identical
          const std::string where = std::string(toString(level)) + " bins " +
                                    std::to_string(params.bins) + " downscale " +
                                    std::to_string(params.downscale) + " yaw " +
                                    std::to_string(yaw_rad) + " frame " + std::to_string(k);
          ASSERT_EQ(a, b) << where;
          ASSERT_TRUE(
              std::equal(portable.grid().begin(), portable.grid().end(), fast.grid().begin()))
              << where;
          if (a) {
            ASSERT_TRUE(std::equal(portable.vector().begin(), portable.vector().end(),
                                   fast.vector().begin()))
                << where;
          }
        }
      }
    }
  }
}

// A smooth 32-bin ground vector: two bumps, at bins 12 and 21.
double twoBumps(double x) {
  return 10.0 + 6.0 * std::exp(-0.5 * (x - 12.0) * (x - 12.0) / 4.0) +
         4.0 * std::exp(-0.5 * (x - 21.0) * (x - 21.0) / 2.0);
}

// A teach vector of 32 bins sampled from \a profile, and its replay copy moved \a shift_bins to
// the right (replay[j] = profile(j − shift_bins)).
struct ProfilePair {
  std::vector<ChangeValue> teach;
  std::vector<ChangeValue> replay;
};
template <typename Profile>
ProfilePair shiftedProfile(Profile&& profile, double shift_bins) {
  ProfilePair pair{std::vector<ChangeValue>(32), std::vector<ChangeValue>(32)};
  for (int j = 0; j < 32; ++j) {
    pair.teach[static_cast<std::size_t>(j)] = static_cast<ChangeValue>(profile(j));
    pair.replay[static_cast<std::size_t>(j)] = static_cast<ChangeValue>(profile(j - shift_bins));
  }
  return pair;
}

TEST(GroundLateralEstimator, ReadsAFractionalShiftInMetres) {
  // GIVEN a smooth 32-bin profile and its copy moved 2.4 bins to the right (5 cm bins)
  const auto [teach, replay] = shiftedProfile(twoBumps, 2.4);
  GroundLateralEstimator estimator;
  ASSERT_FALSE(estimator.configure(32, 5, 0.05, 0.5).has_value());
  // WHEN compared THEN the robot is 0.12 m left (content to the right), to a fifth of a bin
  const GroundLateral lateral = estimator.estimate(teach, replay);
  ASSERT_TRUE(lateral.valid);
  EXPECT_NEAR(lateral.shift_bins, 2.4, 0.2);
  EXPECT_NEAR(lateral.lateral_m, 0.12, 0.01);
  // AND the mirror case reads the other way
  EXPECT_NEAR(estimator.estimate(replay, teach).lateral_m, -0.12, 0.01);
  // AND a mis-sized vector is not compared
  EXPECT_FALSE(estimator.estimate(std::vector<ChangeValue>(31), replay).valid);
}

TEST(GroundLateralEstimator, ReadsAnOffsetBeyondItsSearchWhenCentredNearIt) {
  // GIVEN a 32-bin profile (5 cm bins), its copy moved 9.4 bins (0.47 m) to the right, and an
  // estimator that searches ±0.3 m (6 bins)
  const auto profile = [](double x) {
    return 10.0 + 6.0 * std::exp(-0.5 * (x - 8.0) * (x - 8.0) / 4.0) +
           4.0 * std::exp(-0.5 * (x - 15.0) * (x - 15.0) / 2.0) +
           5.0 * std::exp(-0.5 * (x - 24.0) * (x - 24.0) / 3.0);
  };
  const auto [teach, replay] = shiftedProfile(profile, 9.4);
  GroundLateralEstimator estimator;
  ASSERT_FALSE(estimator.configure(32, 5, 0.05, 0.3).has_value());
  // WHEN compared around 0 alone THEN the offset is out of reach: no reading beyond 0.3 m
  const GroundLateral around_zero = estimator.estimate(teach, replay);
  EXPECT_EQ(estimator.searchCentre_bins(), 0);
  EXPECT_LE(std::abs(around_zero.lateral_m), 0.3 + 1e-9);
  // WHEN the search is also centred where the offset is expected (0.4 m) THEN it is read
  const GroundLateral centred = estimator.estimate(teach, replay, 0.4);
  EXPECT_EQ(estimator.searchCentre_bins(), 6);  // 8 bins, bounded by the search's 6
  ASSERT_TRUE(centred.valid);
  EXPECT_NEAR(centred.lateral_m, 0.47, 0.01);
  EXPECT_GT(centred.confidence, 0.0);
  // AND the mirror case reads the other way around a mirrored centre
  EXPECT_NEAR(estimator.estimate(replay, teach, -0.4).lateral_m, -0.47, 0.01);
}

TEST(GroundLateralEstimator, AWrongCentreNeverHidesAnOffsetNearZero) {
  // GIVEN a profile and its copy moved 2.4 bins (0.12 m) to the right, ±0.3 m searched
  const auto [teach, replay] = shiftedProfile(twoBumps, 2.4);
  GroundLateralEstimator estimator;
  ASSERT_FALSE(estimator.configure(32, 5, 0.05, 0.3).has_value());
  const GroundLateral plain = estimator.estimate(teach, replay);
  EXPECT_NEAR(plain.lateral_m, 0.12, 0.01);
  for (const double centre_m : {-0.3, -5.0, 0.3, 7.0}) {
    // WHEN the centre is wrong, even far beyond the range THEN the offset near 0 is still read
    // (the centre bounded to the search's 6 bins)
    const GroundLateral centred = estimator.estimate(teach, replay, centre_m);
    EXPECT_EQ(std::abs(estimator.searchCentre_bins()), 6) << centre_m;
    EXPECT_NEAR(centred.lateral_m, 0.12, 0.01) << centre_m;
  }
  // AND a centre that rounds to 0 bins, or is not a number, is exactly the search around 0
  for (const double centre_m : {0.02, -0.02, std::nan("")}) {
    const GroundLateral same = estimator.estimate(teach, replay, centre_m);
    EXPECT_EQ(estimator.searchCentre_bins(), 0) << centre_m;
    EXPECT_EQ(same.lateral_m, plain.lateral_m) << centre_m;
    EXPECT_EQ(same.confidence, plain.confidence) << centre_m;
  }
}

TEST(ChangeVectorCodec, KeepsEveryValueWithinHalfACodeAndZerosExact) {
  const std::vector<ChangeValue> v = {0.0F, 0.001F, 17.25F, 3071.96F, 1e-7F};
  std::vector<std::uint16_t> codes(v.size());
  const float scale = encodeChangeVector(v, codes);
  EXPECT_EQ(codes[3], 65535);
  std::vector<ChangeValue> back(v.size());
  decodeChangeVector(codes, scale, back);
  for (std::size_t i = 0; i < v.size(); ++i) {
    EXPECT_NEAR(back[i], v[i], 0.5 * 3071.96 / 65535.0 + 1e-6) << i;
  }
  EXPECT_EQ(back[0], 0.0F);
  // AND an all-zero vector (a stream that saw no change) encodes as zeros
  const std::vector<ChangeValue> zeros(4, 0.0F);
  std::vector<std::uint16_t> zero_codes(4, 99);
  EXPECT_EQ(encodeChangeVector(zeros, zero_codes), 0.0F);
  EXPECT_EQ(zero_codes, std::vector<std::uint16_t>(4, 0));
}

}  // namespace
}  // namespace divsnav::core
