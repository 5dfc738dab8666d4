#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "divsnav/sim/camera_model.h"
#include "divsnav/sim/conditions.h"

namespace divsnav::sim {
namespace {

// Default camera: 640 x 480, 60 degrees: f = 320 / tan(30 deg) = 320 * sqrt(3).
constexpr double kF = 320.0 * 1.7320508075688772;

TEST(CameraModel, FocalLengthOfTheDefaultCamera) {
  // GIVEN the default camera THEN f = 320 sqrt(3) and the principal point is the image centre
  const CameraModel cam;
  EXPECT_NEAR(cam.focalLength_px(), kF, 1e-9);
  EXPECT_DOUBLE_EQ(cam.principalU_px(), 320.0);
  EXPECT_DOUBLE_EQ(cam.principalV_px(), 240.0);
}

TEST(CameraModel, ProjectsKnownPointsToHandComputedPixels) {
  // GIVEN the robot at the origin looking along +x, camera 0.5 m up
  const CameraModel cam;
  const msg::Pose2 robot{0.0, 0.0, 0.0};
  double u = 0, v = 0;
  // WHEN a point straight ahead at camera height THEN it lands on the principal point
  ASSERT_TRUE(cam.project(robot, 10.0, 0.0, 0.5, u, v));
  EXPECT_NEAR(u, 320.0, 1e-9);
  EXPECT_NEAR(v, 240.0, 1e-9);
  // WHEN 1 m to the left at 10 m THEN f/10 pixels left of centre
  ASSERT_TRUE(cam.project(robot, 10.0, 1.0, 0.5, u, v));
  EXPECT_NEAR(u, 320.0 - kF / 10.0, 1e-9);
  // WHEN on the floor 5 m ahead THEN 0.5 f / 5 pixels below centre
  ASSERT_TRUE(cam.project(robot, 5.0, 0.0, 0.0, u, v));
  EXPECT_NEAR(u, 320.0, 1e-9);
  EXPECT_NEAR(v, 240.0 + 0.5 * kF / 5.0, 1e-9);
  // WHEN 2 m above the camera at 4 m, 1 m to the right THEN up and right
  ASSERT_TRUE(cam.project(robot, 4.0, -1.0, 2.5, u, v));
  EXPECT_NEAR(u, 320.0 + kF / 4.0, 1e-9);
  EXPECT_NEAR(v, 240.0 - 2.0 * kF / 4.0, 1e-9);
}

TEST(CameraModel, FollowsTheRobotPose) {
  // GIVEN the robot at (1, 2) heading +y (90 deg)
  const CameraModel cam;
  const msg::Pose2 robot{1.0, 2.0, 0.5 * std::numbers::pi};
  double u = 0, v = 0;
  // WHEN a point 10 m further along +y THEN it is dead ahead
  ASSERT_TRUE(cam.project(robot, 1.0, 12.0, 0.5, u, v));
  EXPECT_NEAR(u, 320.0, 1e-9);
  // WHEN the point is at smaller x (the robot's left when heading +y) THEN it is left of centre
  ASSERT_TRUE(cam.project(robot, 0.0, 12.0, 0.5, u, v));
  EXPECT_NEAR(u, 320.0 - kF / 10.0, 1e-9);
}

TEST(CameraModel, PointsBehindTheCameraAreRejected) {
  const CameraModel cam;
  double u = -7, v = -7;
  // GIVEN points behind or level with the optical centre THEN project() says no and leaves u, v
  EXPECT_FALSE(cam.project({}, -1.0, 0.0, 0.5, u, v));
  EXPECT_FALSE(cam.project({}, 0.0, 3.0, 0.5, u, v));
  EXPECT_EQ(u, -7);
  EXPECT_EQ(v, -7);
}

TEST(CameraModel, PitchDownMovesTheHorizonUp) {
  // GIVEN a camera pitched 5 deg down
  CameraModel cam;
  cam.pitch_deg = 5.0;
  double u = 0, v = 0;
  // WHEN a far point at camera height THEN it appears f tan(5 deg) above the centre row
  ASSERT_TRUE(cam.project({}, 1000.0, 0.0, 0.5, u, v));
  EXPECT_NEAR(v, 240.0 - kF * std::tan(5.0 * std::numbers::pi / 180.0), 1e-6);
}

TEST(CameraModel, PitchIsARotationOfTheCamera) {
  // GIVEN a camera 0.5 m up pitched 30 deg down
  CameraModel cam;
  cam.pitch_deg = 30.0;
  const double p = 30.0 * std::numbers::pi / 180.0;
  double u = 0, v = 0;
  // WHEN a floor point 1 m ahead THEN it projects through the rotated axes: depth along the
  // optical axis x cos p + h sin p, below it h cos p - x sin p (the principal point stays put)
  EXPECT_DOUBLE_EQ(cam.principalV_px(), 240.0);
  ASSERT_TRUE(cam.project({}, 1.0, 0.0, 0.0, u, v));
  const double depth = std::cos(p) + 0.5 * std::sin(p);
  EXPECT_NEAR(v, 240.0 + kF * (0.5 * std::cos(p) - std::sin(p)) / depth, 1e-9);
  // WHEN a floor point 1 m ahead and 0.5 m left THEN its column shrinks with that depth
  ASSERT_TRUE(cam.project({}, 1.0, 0.5, 0.0, u, v));
  EXPECT_NEAR(u, 320.0 - kF * 0.5 / depth, 1e-9);
  // AND a vertical pole off to the side leans in the image: its foot and its top at 1 m above
  // the camera are in different columns (they would share one were pitch a shift of the image)
  double u_foot = 0, u_top = 0;
  ASSERT_TRUE(cam.project({}, 3.0, 1.0, 0.0, u_foot, v));
  ASSERT_TRUE(cam.project({}, 3.0, 1.0, 1.5, u_top, v));
  EXPECT_NEAR(u_foot, 320.0 - kF * 1.0 / (3.0 * std::cos(p) + 0.5 * std::sin(p)), 1e-9);
  EXPECT_NEAR(u_top, 320.0 - kF * 1.0 / (3.0 * std::cos(p) - 1.0 * std::sin(p)), 1e-9);
  EXPECT_LT(u_top, u_foot - 20.0);
}

TEST(CameraModel, ForwardOffsetMovesTheOpticalCentre) {
  // GIVEN a camera 0.2 m ahead of the robot centre
  CameraModel cam;
  cam.forward_offset_m = 0.2;
  double u = 0, v = 0;
  // WHEN a point 10 m ahead of the camera and 1 m left THEN f/10 pixels left
  ASSERT_TRUE(cam.project({}, 10.2, 1.0, 0.5, u, v));
  EXPECT_NEAR(u, 320.0 - kF / 10.0, 1e-9);
  const msg::Pose2 c = cam.cameraPose({1.0, 1.0, std::numbers::pi});
  EXPECT_NEAR(c.x_m, 0.8, 1e-12);
  EXPECT_NEAR(c.y_m, 1.0, 1e-12);
}

TEST(CameraModel, ValidateRejectsBadFields) {
  EXPECT_FALSE(CameraModel{}.validate().has_value());
  CameraModel cam;
  cam.width = 0;
  EXPECT_TRUE(cam.validate().has_value());
  cam = {};
  cam.hfov_deg = 180.0;
  EXPECT_TRUE(cam.validate().has_value());
  cam = {};
  cam.mount_height_m = -0.1;
  EXPECT_TRUE(cam.validate().has_value());
  cam = {};
  cam.pitch_deg = 75.0;
  ASSERT_TRUE(cam.validate().has_value());
  EXPECT_NE(cam.validate()->find("pitch_deg"), std::string::npos);
  cam = {};
  cam.forward_offset_m = std::nan("");
  EXPECT_TRUE(cam.validate().has_value());
}

TEST(Conditions, ValidateNamesTheBadField) {
  EXPECT_FALSE(Conditions{}.validate().has_value());
  // GIVEN one out-of-range field at a time THEN validate() names it
  auto reason = [](auto change) {
    Conditions c;
    change(c);
    return c.validate().value_or("");
  };
  EXPECT_NE(reason([](Conditions& c) { c.illumination_gain = 0.0; }).find("illumination_gain"),
            std::string::npos);
  EXPECT_NE(reason([](Conditions& c) { c.gamma = -1.0; }).find("gamma"), std::string::npos);
  EXPECT_NE(reason([](Conditions& c) {
              c.light_direction_deg = std::nan("");
            }).find("light_direction_deg"),
            std::string::npos);
  EXPECT_NE(reason([](Conditions& c) { c.noise_sigma = -0.5; }).find("noise_sigma"),
            std::string::npos);
  EXPECT_NE(reason([](Conditions& c) { c.auto_exposure_step = 1.0; }).find("auto_exposure_step"),
            std::string::npos);
  EXPECT_NE(reason([](Conditions& c) { c.moving_objects = 65; }).find("moving_objects"),
            std::string::npos);
  EXPECT_NE(reason([](Conditions& c) {
              c.removed_objects_fraction = -0.1;
            }).find("removed_objects_fraction"),
            std::string::npos);
  // AND the edges of the ranges are accepted
  Conditions edge;
  edge.noise_sigma = 0.0;
  edge.moving_objects = 64;
  edge.removed_objects_fraction = 1.0;
  EXPECT_FALSE(edge.validate().has_value());
}

}  // namespace
}  // namespace divsnav::sim
