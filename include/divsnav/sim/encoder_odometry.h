#pragma once

#include "divsnav/hardware/can_bus.h"
#include "divsnav/nav/diff_drive.h"
#include "divsnav/nav/nav_types.h"

namespace divsnav::sim {

/// \brief Host-side dead reckoning from the firmware's ENCODER_POSITIONS frames.
///
/// Wheel-angle counts are differenced modulo 2^32 (divsnav_can.h), turned into wheel travel
/// with the nominal radius and integrated (midpoint heading) into a pose; distance is the
/// summed |travel| of the axle centre. The first frame only sets the reference.
/// Real-time safe, no allocation. Not thread-safe.
class EncoderOdometry {
 public:
  explicit EncoderOdometry(const nav::DiffDriveGeometry& geometry) : geometry_(geometry) {}

  /// \brief Feeds one frame from the bus; frames other than ENCODER_POSITIONS are ignored.
  /// \return true when the pose was updated.
  bool onFrame(const hw::CanFrame& frame);
  /// \brief True once two encoder samples have arrived.
  [[nodiscard]] bool valid() const { return samples_ >= 2; }
  /// \brief The latest odometry, timestamped with its encoder frame.
  [[nodiscard]] const nav::OdometrySample& sample() const { return sample_; }

 private:
  nav::DiffDriveGeometry geometry_;
  nav::OdometrySample sample_;
  int samples_ = 0;
  std::int32_t last_left_ = 0;
  std::int32_t last_right_ = 0;
};

}  // namespace divsnav::sim
