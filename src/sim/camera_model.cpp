#include "divsnav/sim/camera_model.h"

#include <cmath>
#include <numbers>

#include "divsnav/core/units.h"

namespace divsnav::sim {

namespace {
using core::kRadPerDeg;
constexpr double kMinDepth_m = 1e-3;
}  // namespace

double CameraModel::focalLength_px() const {
  return 0.5 * width / std::tan(0.5 * hfov_deg * kRadPerDeg);
}

double CameraModel::principalU_px() const {
  return 0.5 * width;
}

double CameraModel::principalV_px() const {
  return 0.5 * height;
}

msg::Pose2 CameraModel::cameraPose(const msg::Pose2& robot) const {
  return {robot.x_m + forward_offset_m * std::cos(robot.theta_rad),
          robot.y_m + forward_offset_m * std::sin(robot.theta_rad), robot.theta_rad};
}

bool CameraModel::project(const msg::Pose2& robot, double x, double y, double z, double& u,
                          double& v) const {
  const msg::Pose2 cam = cameraPose(robot);
  const double c = std::cos(cam.theta_rad);
  const double s = std::sin(cam.theta_rad);
  const double dx = x - cam.x_m;
  const double dy = y - cam.y_m;
  const double forward = dx * c + dy * s;
  const double left = -dx * s + dy * c;
  const double down = mount_height_m - z;
  const double pitch = pitch_deg * kRadPerDeg;
  const double cos_p = std::cos(pitch);
  const double sin_p = std::sin(pitch);
  const double depth = forward * cos_p + down * sin_p;  // along the optical axis
  if (!(depth >= kMinDepth_m)) {
    return false;
  }
  const double f = focalLength_px();
  u = principalU_px() - f * left / depth;
  v = principalV_px() + f * (down * cos_p - forward * sin_p) / depth;
  return true;
}

std::optional<std::string> CameraModel::validate() const {
  if (width <= 0 || height <= 0 || width > 8192 || height > 8192) {
    return "camera size must be 1..8192 pixels per side, got " + std::to_string(width) + "x" +
           std::to_string(height);
  }
  if (!(hfov_deg > 1.0 && hfov_deg < 170.0)) {
    return "camera hfov_deg must be in (1, 170), got " + std::to_string(hfov_deg);
  }
  if (!(mount_height_m > 0.0 && mount_height_m < 100.0)) {
    return "camera mount_height_m must be in (0, 100), got " + std::to_string(mount_height_m);
  }
  if (!(std::abs(pitch_deg) < 60.0)) {
    return "camera pitch_deg must be in (-60, 60), got " + std::to_string(pitch_deg);
  }
  if (!std::isfinite(forward_offset_m) || std::abs(forward_offset_m) > 10.0) {
    return "camera forward_offset_m must be in [-10, 10], got " + std::to_string(forward_offset_m);
  }
  return std::nullopt;
}

}  // namespace divsnav::sim
