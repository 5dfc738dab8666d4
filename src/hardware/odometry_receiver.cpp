#include "divsnav/hardware/odometry_receiver.h"

#include "divsnav/nav/nav_types.h"

namespace divsnav::hw {

OdometryReceiver::OdometryReceiver(CanBus& bus, const MotorControllerConfig& link,
                                   const nav::WheelOdometryConfig& odometry)
    : receiver_(bus, link), odometry_(odometry) {}

void OdometryReceiver::readFrames(int timeout_ms) {
  int wait_ms = timeout_ms;
  while (receiver_.poll(wait_ms) == Status::kOk) {
    wait_ms = 0;
  }
}

const msg::Odometry& OdometryReceiver::integrate(const EncoderSample& sample) {
  (void)odometry_.update(sample.left_counts, sample.right_counts);
  latest_.timestamp_ns = sample.timestamp_ns;
  latest_.distance_m = odometry_.distance();
  latest_.pose = msg::Pose2{odometry_.pose().x_m, odometry_.pose().y_m,
                            nav::wrapAngle(odometry_.pose().theta_rad)};
  ++samples_;
  return latest_;
}

std::size_t OdometryReceiver::poll(int timeout_ms, nav::OdometryHistory* history) {
  return pollEach(timeout_ms, [history](const msg::Odometry& odometry) {
    if (history != nullptr) {
      (void)history->push(odometry);
    }
  });
}

}  // namespace divsnav::hw
