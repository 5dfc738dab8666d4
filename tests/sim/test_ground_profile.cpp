// The ground profile (core::GroundProfile, core::GroundLateralEstimator) on rendered worlds:
// a sideways offset is read in metres, the yaw compensation undoes a turned camera, a turn
// reads as the offset of the look-ahead point effectiveDistance_m() ahead, and a pitched camera
// mounted ahead of the turning centre reads the same floor.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "divsnav/core/ground_lateral_estimator.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/core/units.h"
#include "divsnav/sim/renderer.h"
#include "divsnav/sim/world.h"

namespace divsnav::sim {
namespace {

using core::kRadPerDeg;

class GroundProfileOnWorld : public ::testing::TestWithParam<WorldPreset> {
 protected:
  void SetUp() override {
    WorldConfig wc;
    wc.preset = GetParam();
    wc.route = {{0, 0, 0}, {10, 0, 0}};
    std::string error;
    world_ = World::generate(wc, &error);
    ASSERT_TRUE(world_) << error;
    useCamera({});
  }

  // Renders through \a camera; the ground profile is told its mount, as a robot's config would.
  void useCamera(const CameraModel& camera) {
    std::string error;
    ASSERT_TRUE(renderer_.configure(*world_, camera, {}, &error)) << error;
    ground_.camera_height_m = camera.mount_height_m;
    ground_.camera_pitch_deg = camera.pitch_deg;
    ground_.camera_hfov_deg = camera.hfov_deg;
    ground_.camera_forward_m = camera.forward_offset_m;
    ASSERT_FALSE(core::validate(ground_).has_value());
  }

  // The ground vector after driving 40 frames 1.5 cm apart from x = 2 m at lateral offset
  // y_m, robot heading heading(k) radians, compensated by yaw(k).
  template <typename Heading, typename Yaw>
  std::vector<core::ChangeValue> drive(double y_m, Heading heading, Yaw yaw) {
    core::GroundProfile profile;
    EXPECT_FALSE(profile.configure(ground_, divs_, 640, 480).has_value());
    std::vector<std::uint8_t> image(640 * 480);
    for (int k = 0; k < 40; ++k) {
      EXPECT_TRUE(renderer_.render({2.0 + 0.015 * k, y_m, heading(k)}, 0.05 * k, image));
      profile.push(core::ImageView{image.data(), 640, 480, 640}, yaw(k));
    }
    EXPECT_TRUE(profile.ready());
    effective_distance_m_ = profile.effectiveDistance_m();
    bin_width_m_ = profile.binWidth_m();
    grid_.assign(profile.grid().begin(), profile.grid().end());
    return {profile.vector().begin(), profile.vector().end()};
  }

  core::GroundLateral compare(const std::vector<core::ChangeValue>& teach,
                              const std::vector<core::ChangeValue>& replay) {
    core::GroundLateralEstimator estimator;
    EXPECT_FALSE(
        estimator
            .configure(ground_.bins, divs_.correlation_window, bin_width_m_, ground_.max_offset_m)
            .has_value());
    return estimator.estimate(teach, replay);
  }

  std::optional<World> world_;
  std::vector<std::uint8_t> grid_;  // the last grid drive() sampled
  Renderer renderer_;
  core::GroundParams ground_;
  core::DivsParams divs_;
  double effective_distance_m_ = 0.0;
  double bin_width_m_ = 0.0;
};

TEST_P(GroundProfileOnWorld, ReadsASidewaysOffsetInMetres) {
  const auto zero = [](int) { return 0.0; };
  // GIVEN the teach's ground vector on the path
  const auto teach = drive(0.0, zero, zero);
  for (const double y : {-0.3, -0.12, 0.07, 0.25}) {
    // WHEN the replay drives the same stretch y metres to the side (+ = left)
    const core::GroundLateral lateral = compare(teach, drive(y, zero, zero));
    // THEN the floor says so to within 3 cm (0.6 bin), confidently
    ASSERT_TRUE(lateral.valid);
    EXPECT_NEAR(lateral.lateral_m, y, 0.03) << "y = " << y;
    EXPECT_GT(lateral.confidence, 0.1) << "y = " << y;
  }
}

TEST_P(GroundProfileOnWorld, YawCompensationUndoesATurnedCamera) {
  const auto zero = [](int) { return 0.0; };
  const auto teach = drive(0.0, zero, zero);
  // GIVEN a replay on the path whose camera swings ±3° while it drives
  const auto swing = [](int k) { return 3.0 * kRadPerDeg * std::sin(0.3 * k); };
  // WHEN its grid is read with the swing compensated
  const core::GroundLateral compensated = compare(teach, drive(0.0, swing, swing));
  // THEN it matches the teach: no offset, confident
  ASSERT_TRUE(compensated.valid);
  EXPECT_NEAR(compensated.lateral_m, 0.0, 0.02);
  EXPECT_GT(compensated.confidence, 0.1);
}

TEST_P(GroundProfileOnWorld, ATurnReadsAsTheOffsetOfTheLookAheadPoint) {
  const auto zero = [](int) { return 0.0; };
  // GIVEN the teach's ground vector and the look-ahead distance X_g its stream measured
  const auto teach = drive(0.0, zero, zero);
  const double look_ahead_m = effective_distance_m_;
  for (const double psi_deg : {-2.0, 2.0}) {
    // WHEN a replay on the path is turned by ψ, uncompensated
    const double psi = psi_deg * kRadPerDeg;
    const core::GroundLateral turned = compare(teach, drive(
                                                          0.0, [psi](int) { return psi; }, zero));
    // THEN it reads as the offset X_g·ψ of that look-ahead point, to within a fifth of a bin (the
    // mean row distance, 2.35 m, is off by 2 to 3 cm here: the comparison's weight is nearer)
    ASSERT_TRUE(turned.valid);
    EXPECT_NEAR(turned.lateral_m, look_ahead_m * psi, 0.01) << "ψ = " << psi_deg << "°";
  }
}

TEST_P(GroundProfileOnWorld, APitchedCameraAheadOfTheCentreReadsASidewaysOffset) {
  // GIVEN a camera pitched 10° down, 0.15 m ahead of the turning centre, and the teach's vector
  CameraModel camera;
  camera.pitch_deg = 10.0;
  camera.forward_offset_m = 0.15;
  useCamera(camera);
  const auto zero = [](int) { return 0.0; };
  const auto teach = drive(0.0, zero, zero);
  for (const double y : {-0.2, -0.12, 0.07, 0.2}) {
    // WHEN the replay drives the same stretch y metres to the side (+ = left)
    const core::GroundLateral lateral = compare(teach, drive(y, zero, zero));
    // THEN the floor says so to within 2 cm, confidently
    ASSERT_TRUE(lateral.valid);
    EXPECT_NEAR(lateral.lateral_m, y, 0.02) << "y = " << y;
    EXPECT_GT(lateral.confidence, 0.1) << "y = " << y;
  }
}

INSTANTIATE_TEST_SUITE_P(Presets, GroundProfileOnWorld,
                         ::testing::Values(WorldPreset::kCorridor, WorldPreset::kEntrance,
                                           WorldPreset::kParking));

TEST(GroundProfileGeometry, TheGridSeesABoxWhereItStands) {
  for (const double pitch_deg : {0.0, 10.0, 25.0}) {
    // GIVEN a black box whose near face stands 2 m ahead of the robot's turning centre, seen by
    // a camera 0.2 m ahead of that centre, pitched down
    Environment env;
    env.floor = Material::kPaving;
    World world = World::empty(env, TextureSet::procedural(1));
    std::vector<Surface> faces;
    const double xs[5] = {2.0, 2.6, 2.6, 2.0, 2.0};
    const double ys[5] = {0.4, 0.4, -0.4, -0.4, 0.4};
    for (int k = 0; k < 4; ++k) {
      Surface face;
      face.x0_m = xs[k];
      face.y0_m = ys[k];
      face.x1_m = xs[k + 1];
      face.y1_m = ys[k + 1];
      face.z_top_m = 1.0;
      face.material = Material::kMarkerBlack;
      faces.push_back(face);
    }
    (void)world.addObject({2.3, 0.0, false}, faces);
    CameraModel camera;
    camera.pitch_deg = pitch_deg;
    camera.forward_offset_m = 0.2;
    Renderer renderer;
    std::string error;
    ASSERT_TRUE(renderer.configure(world, camera, {}, &error)) << error;
    core::GroundParams ground;
    ground.camera_pitch_deg = pitch_deg;
    ground.camera_forward_m = 0.2;
    core::GroundProfile profile;
    ASSERT_FALSE(profile.configure(ground, core::DivsParams{}, 640, 480).has_value());
    std::vector<std::uint8_t> image(640 * 480);
    ASSERT_TRUE(renderer.render({}, 0.0, image));
    (void)profile.push(core::ImageView{image.data(), 640, 480, 640}, 0.0);
    // WHEN the grid's two centre columns are read from near to far
    const int width = profile.gridWidth();
    const auto distances = profile.rowDistances_m();
    double first_black_m = -1.0;
    for (int r = profile.gridHeight() - 1; r >= 0 && first_black_m < 0.0; --r) {
      const std::size_t at = static_cast<std::size_t>(r * width + width / 2);
      if (profile.grid()[at - 1] < 8 && profile.grid()[at] < 8) {
        first_black_m = distances[static_cast<std::size_t>(r)];
      }
    }
    // THEN the floor ends where the box stands, to within two grid rows (2.5 cm at 2 m)
    EXPECT_NEAR(first_black_m, 2.0, 0.04) << "pitch " << pitch_deg << "°";
  }
}

}  // namespace
}  // namespace divsnav::sim
