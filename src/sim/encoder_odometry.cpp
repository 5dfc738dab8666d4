#include "divsnav/sim/encoder_odometry.h"

#include <cmath>

#include "divsnav_can.h"

namespace divsnav::sim {

bool EncoderOdometry::onFrame(const hw::CanFrame& frame) {
  if (frame.extended || frame.error ||
      divsnav_can_command_of(frame.id) != DIVSNAV_CAN_CMD_ENCODER_POSITIONS) {
    return false;
  }
  divsnav_can_encoder_positions m{};
  if (!divsnav_can_unpack_encoder_positions(&m, frame.data.data(), frame.dlc)) {
    return false;
  }
  if (samples_ > 0) {
    // Differences modulo 2^32, read as signed.
    const std::uint32_t dl =
        static_cast<std::uint32_t>(m.left_counts) - static_cast<std::uint32_t>(last_left_);
    const std::uint32_t dr =
        static_cast<std::uint32_t>(m.right_counts) - static_cast<std::uint32_t>(last_right_);
    const double left_m =
        divsnav_can_to_i32(dl) * DIVSNAV_CAN_POSITION_RAD_PER_COUNT * geometry_.wheel_radius_m;
    const double right_m =
        divsnav_can_to_i32(dr) * DIVSNAV_CAN_POSITION_RAD_PER_COUNT * geometry_.wheel_radius_m;
    const double ds = 0.5 * (left_m + right_m);
    const double dtheta = (right_m - left_m) / geometry_.track_width_m;
    const double mid = sample_.pose.theta_rad + 0.5 * dtheta;
    sample_.pose.x_m += ds * std::cos(mid);
    sample_.pose.y_m += ds * std::sin(mid);
    sample_.pose.theta_rad = nav::wrapAngle(sample_.pose.theta_rad + dtheta);
    sample_.distance_m += std::abs(ds);
  }
  last_left_ = m.left_counts;
  last_right_ = m.right_counts;
  sample_.timestamp_ns = frame.timestamp_ns;
  ++samples_;
  return true;
}

}  // namespace divsnav::sim
