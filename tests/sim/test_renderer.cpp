#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "divsnav/sim/renderer.h"
#include "test_world_helpers.h"

namespace divsnav::sim {
namespace {

using testing::countDifferent;
using testing::mean;
using testing::meanAbsDiff;
using testing::renderOnce;
using testing::straightRoute;

constexpr double kF = 320.0 * 1.7320508075688772;  // default camera focal length, pixels
constexpr double kMinGradient = 1.0;               // gray levels per pixel; flat regions are ~0.1

World generated(WorldPreset preset, std::uint64_t seed) {
  std::string error;
  auto w = World::generate(straightRoute(preset, seed), &error);
  EXPECT_TRUE(w) << error;
  return std::move(*w);
}

/// An outdoor world without objects: textured floor and sky only.
World emptyOutdoor() {
  Environment env;
  env.floor = Material::kPaving;
  return World::empty(env, TextureSet::procedural(1));
}

std::vector<Surface> markerBox(double cx, double cy, double half, double z0, double z1) {
  std::vector<Surface> faces;
  const double xs[5] = {cx - half, cx + half, cx + half, cx - half, cx - half};
  const double ys[5] = {cy - half, cy - half, cy + half, cy + half, cy - half};
  for (int k = 0; k < 4; ++k) {
    Surface s;
    s.x0_m = xs[k];
    s.y0_m = ys[k];
    s.x1_m = xs[k + 1];
    s.y1_m = ys[k + 1];
    s.z_bottom_m = z0;
    s.z_top_m = z1;
    s.material = Material::kMarkerBlack;
    faces.push_back(s);
  }
  return faces;
}

Surface markerPole(double x, double y, double r, double height) {
  Surface s;
  s.shape = SurfaceShape::kCylinder;
  s.x0_m = s.x1_m = x;
  s.y0_m = s.y1_m = y;
  s.radius_m = r;
  s.z_top_m = height;
  s.material = Material::kMarkerBlack;
  return s;
}

/// Mean column of the pixels equal to 0 within columns [c0, c1).
double blackCentroid(const std::vector<std::uint8_t>& img, int width, int c0, int c1) {
  double sum = 0, n = 0;
  for (std::size_t i = 0; i < img.size(); ++i) {
    const int col = static_cast<int>(i % static_cast<std::size_t>(width));
    if (img[i] == 0 && col >= c0 && col < c1) {
      sum += col + 0.5;
      n += 1;
    }
  }
  return n > 0 ? sum / n : -1.0;
}

TEST(Renderer, RefusesBadConfigurationAndBuffers) {
  const World w = emptyOutdoor();
  Renderer r;
  std::vector<std::uint8_t> img(640 * 480);
  // GIVEN an unconfigured renderer THEN render() refuses
  EXPECT_FALSE(r.configured());
  EXPECT_FALSE(r.render({}, 0.0, img));
  std::string error;
  // GIVEN an invalid camera or conditions THEN configure() fails with the field named
  CameraModel bad_cam;
  bad_cam.hfov_deg = 0.0;
  EXPECT_FALSE(r.configure(w, bad_cam, {}, &error));
  EXPECT_NE(error.find("hfov_deg"), std::string::npos);
  Conditions bad_cond;
  bad_cond.removed_objects_fraction = 1.5;
  EXPECT_FALSE(r.configure(w, {}, bad_cond, &error));
  EXPECT_NE(error.find("removed_objects_fraction"), std::string::npos);
  // GIVEN a corridor and a camera above its ceiling THEN configure() fails
  CameraModel tall;
  tall.mount_height_m = 3.5;
  EXPECT_FALSE(r.configure(generated(WorldPreset::kCorridor, 1), tall, {}, &error));
  EXPECT_NE(error.find("ceiling"), std::string::npos);
  // GIVEN a good configuration THEN render() needs exactly width*height bytes
  ASSERT_TRUE(r.configure(w, {}, {}, &error)) << error;
  std::vector<std::uint8_t> small(640 * 479, 7);
  EXPECT_FALSE(r.render({}, 0.0, small));
  EXPECT_EQ(small.front(), 7);
  // AND a finite pose and time
  img.assign(img.size(), 7);
  EXPECT_FALSE(r.render({std::nan(""), 0.0, 0.0}, 0.0, img));
  EXPECT_FALSE(r.render({0.0, 0.0, std::numeric_limits<double>::infinity()}, 0.0, img));
  EXPECT_FALSE(r.render({}, std::nan(""), img));
  EXPECT_EQ(img.front(), 7);
  EXPECT_TRUE(r.render({}, 0.0, img));
}

TEST(Renderer, ExtremeCamerasAndPosesStillRender) {
  // GIVEN wide, narrow, tall, pitched cameras and poses inside walls or far from the world
  CameraModel wide;
  wide.hfov_deg = 169.0;
  wide.width = 1000;
  wide.height = 60;
  CameraModel narrow;
  narrow.hfov_deg = 1.5;
  narrow.width = 64;
  narrow.height = 400;
  narrow.pitch_deg = -59.0;
  CameraModel low;
  low.mount_height_m = 0.01;
  low.pitch_deg = 59.0;
  for (auto preset : {WorldPreset::kCorridor, WorldPreset::kParking}) {
    const World w = generated(preset, 3);
    for (const CameraModel& cam : {wide, narrow, low}) {
      for (const msg::Pose2& pose :
           {msg::Pose2{0.0, 1.2, 1.0}, msg::Pose2{5.0, -1.0, -2.0}, msg::Pose2{9e5, -9e5, 0.3}}) {
        // THEN every frame renders (the sanitizer build checks that nothing overflows)
        const auto img = renderOnce(w, cam, {}, pose, 0.0);
        EXPECT_EQ(img.size(),
                  static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height));
      }
    }
  }
}

TEST(Renderer, AFailedReconfigureKeepsThePreviousOne) {
  // GIVEN a renderer configured with half the light
  const World w = emptyOutdoor();
  Renderer r;
  std::string error;
  Conditions dim;
  dim.illumination_gain = 0.5;
  ASSERT_TRUE(r.configure(w, {}, dim, &error)) << error;
  std::vector<std::uint8_t> before(640 * 480), after(640 * 480);
  ASSERT_TRUE(r.render({}, 0.0, before));
  // WHEN configure() is called again with a bad camera
  CameraModel bad;
  bad.width = -1;
  EXPECT_FALSE(r.configure(w, bad, {}, &error));
  // THEN it still renders the old configuration
  EXPECT_TRUE(r.configured());
  EXPECT_EQ(r.camera().width, 640);
  ASSERT_TRUE(r.render({}, 0.0, after));
  EXPECT_TRUE(before == after);
  // AND a good reconfigure takes effect
  ASSERT_TRUE(r.configure(w, {}, {}, &error)) << error;
  ASSERT_TRUE(r.render({}, 0.0, after));
  EXPECT_GT(mean(after), 1.8 * mean(before));
}

TEST(Renderer, DrawsAKnownObjectWhereProjectSaysItIs) {
  // GIVEN a black box 0.6 m wide, 0.2-1.4 m high, 6 m ahead, seen by a pitched camera mounted
  // ahead of the robot centre from a rotated pose
  World w = emptyOutdoor();
  (void)w.addObject({6.0, 0.8, false}, markerBox(6.0, 0.8, 0.3, 0.2, 1.4));
  CameraModel cam;
  cam.pitch_deg = 4.0;
  cam.forward_offset_m = 0.1;
  cam.mount_height_m = 0.6;
  const msg::Pose2 pose{0.3, -0.2, 0.1};
  const auto img = renderOnce(w, cam, {}, pose, 0.0);
  ASSERT_EQ(img.size(), 640u * 480u);
  // WHEN the box's corners are projected
  double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
  for (double x : {5.7, 6.3}) {
    for (double y : {0.5, 1.1}) {
      for (double z : {0.2, 1.4}) {
        double u = 0, v = 0;
        ASSERT_TRUE(cam.project(pose, x, y, z, u, v));
        umin = std::min(umin, u);
        umax = std::max(umax, u);
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
      }
    }
  }
  // THEN the black pixels' bounding box is the corners' one (pixel centres inside), +-1 px
  int c0 = 640, c1 = -1, r0 = 480, r1 = -1;
  for (int j = 0; j < 480; ++j) {
    for (int i = 0; i < 640; ++i) {
      if (img[static_cast<std::size_t>(j) * 640 + static_cast<std::size_t>(i)] == 0) {
        c0 = std::min(c0, i);
        c1 = std::max(c1, i);
        r0 = std::min(r0, j);
        r1 = std::max(r1, j);
      }
    }
  }
  ASSERT_GE(c1, 0) << "box not drawn";
  EXPECT_NEAR(c0, std::ceil(umin - 0.5), 1.0);
  EXPECT_NEAR(c1, std::floor(umax - 0.5), 1.0);
  EXPECT_NEAR(r0, std::ceil(vmin - 0.5), 1.0);
  EXPECT_NEAR(r1, std::ceil(vmax - 0.5) - 1.0, 1.0);
  // AND the projected centre of the face towards the camera is black, points beside it are not
  double u = 0, v = 0;
  ASSERT_TRUE(cam.project(pose, 5.7, 0.8, 0.8, u, v));
  EXPECT_EQ(img[static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u)], 0);
  ASSERT_TRUE(cam.project(pose, 5.7, 1.6, 0.8, u, v));
  EXPECT_NE(img[static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u)], 0);
}

TEST(Renderer, APitchedCameraIsARotatedPinhole) {
  // GIVEN a black box 4 m ahead, 1.2 m to the left, from the floor to 0.8 m, and a thin black
  // pole to the right, seen by a camera pitched 15 deg down
  World w = emptyOutdoor();
  (void)w.addObject({4.0, 1.2, false}, markerBox(4.0, 1.2, 0.3, 0.0, 0.8));
  w.addStructure(markerPole(4.0, -1.0, 0.02, 1.0));
  CameraModel cam;
  cam.pitch_deg = 15.0;
  const auto img = renderOnce(w, cam, {}, {}, 0.0);
  ASSERT_EQ(img.size(), 640u * 480u);
  // WHEN the box's corners are projected THEN the black pixels left of the centre fill their
  // bounding box (pixel centres inside), +-1 px
  double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
  for (double x : {3.7, 4.3}) {
    for (double y : {0.9, 1.5}) {
      for (double z : {0.0, 0.8}) {
        double u = 0, v = 0;
        ASSERT_TRUE(cam.project({}, x, y, z, u, v));
        umin = std::min(umin, u);
        umax = std::max(umax, u);
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
      }
    }
  }
  int c0 = 640, c1 = -1, r0 = 480, r1 = -1;
  for (int j = 0; j < 480; ++j) {
    for (int i = 0; i < 320; ++i) {
      if (img[static_cast<std::size_t>(j) * 640 + static_cast<std::size_t>(i)] == 0) {
        c0 = std::min(c0, i);
        c1 = std::max(c1, i);
        r0 = std::min(r0, j);
        r1 = std::max(r1, j);
      }
    }
  }
  ASSERT_GE(c1, 0) << "box not drawn";
  EXPECT_NEAR(c0, std::ceil(umin - 0.5), 1.0);
  EXPECT_NEAR(c1, std::floor(umax - 0.5), 1.0);
  EXPECT_NEAR(r0, std::ceil(vmin - 0.5), 1.0);
  EXPECT_NEAR(r1, std::ceil(vmax - 0.5) - 1.0, 1.0);
  // AND the pole leans as project() says: its black pixels sit at its projected column on the
  // row of every height, and its top is well right of its foot
  double u_foot = 0, u_top = 0, v = 0;
  for (double z : {0.1, 0.5, 0.9}) {
    double u = 0;
    ASSERT_TRUE(cam.project({}, 4.0, -1.0, z, u, v));
    const auto row = static_cast<int>(v);
    std::vector<std::uint8_t> line(img.begin() + row * 640, img.begin() + (row + 1) * 640);
    EXPECT_NEAR(blackCentroid(line, 640, 320, 640), u, 1.0) << "z = " << z;
    (z < 0.5 ? u_foot : u_top) = u;
  }
  EXPECT_GT(u_top, u_foot + 5.0);
}

TEST(Renderer, OneSidedFacesAreSeenOnlyFromOutside) {
  auto blackPixels = [](const std::vector<std::uint8_t>& img) {
    return std::count(img.begin(), img.end(), std::uint8_t{0});
  };
  for (bool towards_camera : {true, false}) {
    // GIVEN a one-sided black wall 5 m ahead whose outside (its right) faces the camera or not
    World w = emptyOutdoor();
    Surface s;
    s.x0_m = s.x1_m = 5.0;
    s.y0_m = towards_camera ? 1.0 : -1.0;
    s.y1_m = -s.y0_m;
    s.z_top_m = 1.0;
    s.material = Material::kMarkerBlack;
    s.one_sided = true;
    w.addStructure(s);
    const auto img = renderOnce(w, {}, {}, {}, 0.0);
    // THEN it is drawn (2 m x 1 m at 5 m: about 222 x 111 pixels) only when its outside faces us
    if (towards_camera) {
      EXPECT_NEAR(static_cast<double>(blackPixels(img)), (2.0 * kF / 5.0) * (kF / 5.0), 500.0);
    } else {
      EXPECT_EQ(blackPixels(img), 0);
    }
  }
}

TEST(Renderer, NearObjectsMoveMoreThanFarOnesForASidewaysStep) {
  // GIVEN a thin black pole 3 m ahead (left of centre) and a thick one 30 m ahead (right)
  World w = emptyOutdoor();
  (void)w.addObject({3.0, 0.5, false}, {markerPole(3.0, 0.5, 0.05, 2.0)});
  (void)w.addObject({30.0, -5.0, false}, {markerPole(30.0, -5.0, 0.5, 6.0)});
  const CameraModel cam;
  // WHEN the robot steps 0.2 m to its left
  const auto before = renderOnce(w, cam, {}, {0.0, 0.0, 0.0}, 0.0);
  const auto after = renderOnce(w, cam, {}, {0.0, 0.2, 0.0}, 0.0);
  const double near0 = blackCentroid(before, 640, 0, 320);
  const double near1 = blackCentroid(after, 640, 0, 320);
  const double far0 = blackCentroid(before, 640, 320, 640);
  const double far1 = blackCentroid(after, 640, 320, 640);
  ASSERT_GT(near0, 0);
  ASSERT_GT(far0, 0);
  // THEN both move right by f * 0.2 / depth: ~37 px for the near pole, ~3.7 px for the far one
  EXPECT_NEAR(near1 - near0, kF * 0.2 / 3.0, 2.0);
  EXPECT_NEAR(far1 - far0, kF * 0.2 / 30.0, 1.0);
  EXPECT_GT(near1 - near0, 5.0 * (far1 - far0));
}

TEST(Renderer, TurningRotatesTheSkyButDoesNotTranslateIt) {
  // GIVEN an empty outdoor world
  const World w = emptyOutdoor();
  const CameraModel cam;
  // WHEN the robot moves 5 m sideways THEN the sky rows are unchanged (it is at infinity)
  const auto a = renderOnce(w, cam, {}, {0.0, 0.0, 0.0}, 0.0);
  const auto b = renderOnce(w, cam, {}, {0.0, 5.0, 0.0}, 0.0);
  const std::size_t sky_bytes = 200u * 640u;
  EXPECT_TRUE(std::equal(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(sky_bytes), b.begin()));
  // AND the floor rows are not
  EXPECT_FALSE(std::equal(a.begin() + 300 * 640, a.end(), b.begin() + 300 * 640));
  // WHEN it turns 10 deg left THEN the sky shifts right by about f tan(10 deg) pixels
  const auto c = renderOnce(w, cam, {}, {0.0, 0.0, 10.0 * std::numbers::pi / 180.0}, 0.0);
  const cv::Mat row_a(1, 640, CV_8U, const_cast<std::uint8_t*>(a.data() + 100 * 640));
  const cv::Mat row_c(1, 640, CV_8U, const_cast<std::uint8_t*>(c.data() + 100 * 640));
  int best_shift = 0;
  double best = 1e18;
  for (int shift = 0; shift < 200; ++shift) {
    double err = 0;
    for (int i = 300; i < 640; ++i) {
      const double d = row_a.at<std::uint8_t>(0, i - shift) - row_c.at<std::uint8_t>(0, i);
      err += d * d;
    }
    if (err < best) {
      best = err;
      best_shift = shift;
    }
  }
  EXPECT_NEAR(best_shift, kF * std::tan(10.0 * std::numbers::pi / 180.0), 12.0);
}

TEST(Renderer, SameSeedsGiveIdenticalBytesOtherSeedsDifferentImages) {
  Conditions cond;
  cond.noise_sigma = 3.0;
  cond.moving_objects = 6;
  cond.auto_exposure_step = 0.2;
  cond.removed_objects_fraction = 0.3;
  cond.seed = 11;
  const CameraModel cam;
  for (auto preset : {WorldPreset::kCorridor, WorldPreset::kEntrance, WorldPreset::kParking}) {
    SCOPED_TRACE(std::string(worldPresetName(preset)));
    // GIVEN two independently generated worlds and renderers with the same seeds
    const auto a = renderOnce(generated(preset, 4), cam, cond, {2.0, 0.1, 0.05}, 3.3);
    const auto b = renderOnce(generated(preset, 4), cam, cond, {2.0, 0.1, 0.05}, 3.3);
    // THEN the bytes are identical
    ASSERT_EQ(a.size(), 640u * 480u);
    EXPECT_TRUE(a == b);
    // AND another world seed gives a clearly different view
    const auto c = renderOnce(generated(preset, 5), cam, cond, {2.0, 0.1, 0.05}, 3.3);
    EXPECT_GT(meanAbsDiff(a, c), 8.0);
  }
}

/// Mean absolute gradient (|dx| + |dy|) in each cell of a 4 x 4 grid.
std::vector<double> gradientGrid(const std::vector<std::uint8_t>& img) {
  std::vector<double> cells(16, 0.0);
  std::vector<double> counts(16, 0.0);
  for (int j = 0; j + 1 < 480; ++j) {
    for (int i = 0; i + 1 < 640; ++i) {
      const std::size_t p = static_cast<std::size_t>(j) * 640 + static_cast<std::size_t>(i);
      const int g = std::abs(img[p + 1] - img[p]) + std::abs(img[p + 640] - img[p]);
      const std::size_t cell = static_cast<std::size_t>((j / 120) * 4 + i / 160);
      cells[cell] += g;
      counts[cell] += 1;
    }
  }
  for (std::size_t k = 0; k < 16; ++k) {
    cells[k] /= counts[k];
  }
  return cells;
}

TEST(Renderer, EveryPresetIsTexturedInEveryImageRegion) {
  for (auto preset : {WorldPreset::kCorridor, WorldPreset::kEntrance, WorldPreset::kParking}) {
    SCOPED_TRACE(std::string(worldPresetName(preset)));
    // GIVEN the view from three places along the route
    const World w = generated(preset, 2);
    for (double x : {0.0, 5.0, 10.0}) {
      const auto img = renderOnce(w, {}, {}, {x, 0.0, 0.0}, 0.0);
      ASSERT_EQ(img.size(), 640u * 480u);
      // THEN every cell of a 4x4 grid has edges (no flat wall, floor or sky anywhere)
      const auto g = gradientGrid(img);
      for (std::size_t k = 0; k < g.size(); ++k) {
        EXPECT_GT(g[k], kMinGradient) << "x=" << x << " cell " << k;
      }
    }
  }
}

TEST(Conditions, GainScalesAndGammaDarkensTheImage) {
  const World w = generated(WorldPreset::kCorridor, 3);
  const msg::Pose2 pose{1.0, 0.0, 0.0};
  const auto base = renderOnce(w, {}, {}, pose, 0.0);
  // GIVEN half the illumination THEN the mean halves (up to rounding)
  Conditions dim;
  dim.illumination_gain = 0.5;
  const auto half = renderOnce(w, {}, dim, pose, 0.0);
  EXPECT_NEAR(mean(half) / mean(base), 0.5, 0.01);
  // GIVEN gamma 2 THEN every pixel is at most as bright and the mean drops clearly
  Conditions g2;
  g2.gamma = 2.0;
  const auto dark = renderOnce(w, {}, g2, pose, 0.0);
  for (std::size_t i = 0; i < base.size(); ++i) {
    ASSERT_LE(dark[i], base[i]);
  }
  EXPECT_LT(mean(dark), 0.75 * mean(base));
}

TEST(Conditions, NoiseAddsTheRequestedVariance) {
  const World w = generated(WorldPreset::kParking, 3);
  const auto clean = renderOnce(w, {}, {}, {}, 0.0);
  Conditions noisy;
  noisy.noise_sigma = 4.0;
  noisy.seed = 5;
  const auto a = renderOnce(w, {}, noisy, {}, 0.0);
  const auto b = renderOnce(w, {}, noisy, {}, 0.04);  // the next frame
  // THEN the difference to the clean image has a standard deviation of about sigma
  double s = 0, s2 = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = int{a[i]} - int{clean[i]};
    s += d;
    s2 += d * d;
  }
  const double n = static_cast<double>(a.size());
  EXPECT_NEAR(s / n, 0.0, 0.2);
  EXPECT_NEAR(std::sqrt(s2 / n - (s / n) * (s / n)), 4.0, 0.4);
  // AND the noise of two frames differs
  EXPECT_GT(countDifferent(a, b), a.size() / 2);
}

TEST(Conditions, LightDirectionChangesTheShading) {
  const World w = generated(WorldPreset::kCorridor, 3);
  // GIVEN the light coming from the left (+y, 90 deg) instead of from ahead (0 deg)
  Conditions side;
  side.light_direction_deg = 90.0;
  const auto a = renderOnce(w, {}, {}, {}, 0.0);
  const auto b = renderOnce(w, {}, side, {}, 0.0);
  double left_a = 0, left_b = 0, right_a = 0, right_b = 0;
  for (int j = 120; j < 360; ++j) {
    for (int i = 0; i < 60; ++i) {
      left_a += a[static_cast<std::size_t>(j * 640 + i)];
      left_b += b[static_cast<std::size_t>(j * 640 + i)];
      right_a += a[static_cast<std::size_t>(j * 640 + 639 - i)];
      right_b += b[static_cast<std::size_t>(j * 640 + 639 - i)];
    }
  }
  // THEN the right wall, which faces the light, goes from ambient (0.6) to fully lit (1.0),
  // while the left wall, facing away, keeps its ambient level
  EXPECT_NEAR(right_b / right_a, 1.0 / 0.6, 0.1);
  EXPECT_NEAR(left_b / left_a, 1.0, 0.05);
}

TEST(Conditions, OutdoorWallsCastShadowsAwayFromTheLight) {
  // GIVEN a 3 m high wall across the view 10 m ahead, outdoors
  World w = emptyOutdoor();
  Surface wall;
  wall.x0_m = wall.x1_m = 10.0;
  wall.y0_m = -3.0;
  wall.y1_m = 3.0;
  wall.z_top_m = 3.0;
  wall.material = Material::kBrick;
  w.addStructure(wall);
  const CameraModel cam;
  Conditions from_ahead, from_behind;
  from_ahead.light_direction_deg = 0.0;     // light beyond the wall: shadow towards us
  from_behind.light_direction_deg = 180.0;  // light behind us: shadow behind the wall
  const auto shaded = renderOnce(w, cam, from_ahead, {}, 0.0);
  const auto lit = renderOnce(w, cam, from_behind, {}, 0.0);
  auto at = [&](const std::vector<std::uint8_t>& img, double x, double y) {
    double u = 0, v = 0;
    EXPECT_TRUE(cam.project({}, x, y, 0.0, u, v));
    return static_cast<double>(
        img[static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u)]);
  };
  // THEN the floor 1-2.5 m in front of the wall is in its shadow (a wall's height long) only
  // with the light from beyond, darkened to 165/256
  for (double x : {7.5, 8.0, 9.0}) {
    for (double y : {-1.0, 0.0, 1.5}) {
      EXPECT_NEAR(at(shaded, x, y) / at(lit, x, y), 165.0 / 256.0, 0.03) << x << "," << y;
    }
  }
  // AND the floor beyond the shadow's length is lit in both
  for (double y : {-1.0, 0.0, 1.5}) {
    EXPECT_EQ(at(shaded, 6.0, y), at(lit, 6.0, y));
  }
}

TEST(Conditions, RemovedObjectsAndOpenDoorsChangeTheLandscape) {
  for (auto preset : {WorldPreset::kCorridor, WorldPreset::kParking, WorldPreset::kEntrance}) {
    SCOPED_TRACE(std::string(worldPresetName(preset)));
    const World w = generated(preset, 6);
    Conditions none;
    none.seed = 9;
    Conditions half = none;
    half.removed_objects_fraction = 0.5;
    std::size_t changed = 0;
    for (double x : {0.0, 4.0, 8.0}) {
      const auto base = renderOnce(w, {}, {}, {x, 0.0, 0.0}, 0.0);
      // GIVEN 0 % removed THEN the image is the default one
      EXPECT_TRUE(renderOnce(w, {}, none, {x, 0.0, 0.0}, 0.0) == base);
      // GIVEN half the objects removed or moved THEN part of the image changes
      changed += countDifferent(base, renderOnce(w, {}, half, {x, 0.0, 0.0}, 0.0));
    }
    EXPECT_GT(changed, 3u * 640u * 480u / 100u);
  }
  // GIVEN a corridor with its doors open THEN the views along the route change
  const World corridor = generated(WorldPreset::kCorridor, 6);
  Conditions open;
  open.doors_open = true;
  std::size_t changed = 0;
  for (double x : {0.0, 3.0, 6.0, 9.0}) {
    changed += countDifferent(renderOnce(corridor, {}, {}, {x, 0.0, 0.0}, 0.0),
                              renderOnce(corridor, {}, open, {x, 0.0, 0.0}, 0.0));
  }
  EXPECT_GT(changed, 4u * 640u * 480u / 100u);
}

TEST(Conditions, PeopleWalkAcrossTheRouteOverTime) {
  const World w = generated(WorldPreset::kEntrance, 2);
  // GIVEN no movers THEN time alone changes nothing
  const auto still0 = renderOnce(w, {}, {}, {}, 0.0);
  EXPECT_TRUE(renderOnce(w, {}, {}, {}, 1.0) == still0);
  // GIVEN eight people THEN the view from a fixed pose changes from one second to the next
  Conditions people;
  people.moving_objects = 8;
  people.seed = 4;
  const auto t0 = renderOnce(w, {}, people, {}, 0.0);
  const auto t1 = renderOnce(w, {}, people, {}, 1.0);
  EXPECT_GT(countDifferent(t0, still0), 500u);
  EXPECT_GT(countDifferent(t0, t1), 500u);
}

TEST(Conditions, AutoExposureJumpsOccasionallyWithinItsStep) {
  const World w = generated(WorldPreset::kCorridor, 2);
  const double base = mean(renderOnce(w, {}, {}, {}, 0.0));
  Conditions ae;
  ae.auto_exposure_step = 0.2;
  ae.seed = 3;
  // GIVEN 40 s of frames at a fixed pose, sampled every 0.5 s
  std::set<long> levels;
  for (int k = 0; k < 80; ++k) {
    const double m = mean(renderOnce(w, {}, ae, {}, 0.5 * k + 0.25));
    // THEN the brightness stays within the step and takes several distinct levels
    ASSERT_GT(m, 0.75 * base);
    ASSERT_LT(m, 1.25 * base);
    levels.insert(std::lround(100.0 * m / base));
  }
  EXPECT_GE(levels.size(), 3u);
}

}  // namespace
}  // namespace divsnav::sim
