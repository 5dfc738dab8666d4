#include "divsnav/nav/nav_types.h"

#include <cmath>
#include <numbers>

namespace divsnav::nav {

double wrapAngle(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle_rad + std::numbers::pi, kTwoPi);
  if (wrapped <= 0.0) {
    wrapped += kTwoPi;
  }
  return wrapped - std::numbers::pi;
}

msg::Pose2 compose(const msg::Pose2& base, const msg::Pose2& delta) {
  const double c = std::cos(base.theta_rad);
  const double s = std::sin(base.theta_rad);
  return msg::Pose2{base.x_m + c * delta.x_m - s * delta.y_m,
                    base.y_m + s * delta.x_m + c * delta.y_m,
                    wrapAngle(base.theta_rad + delta.theta_rad)};
}

msg::Pose2 relative(const msg::Pose2& base, const msg::Pose2& pose) {
  const double c = std::cos(base.theta_rad);
  const double s = std::sin(base.theta_rad);
  const double dx = pose.x_m - base.x_m;
  const double dy = pose.y_m - base.y_m;
  return msg::Pose2{c * dx + s * dy, -s * dx + c * dy, wrapAngle(pose.theta_rad - base.theta_rad)};
}

}  // namespace divsnav::nav
