#pragma once

#include <cstdint>

#include "divsnav/msg/geometry.h"

namespace divsnav::nav {

/// \brief Geometry and encoder scale of a differential-drive base for odometry.
struct WheelOdometryConfig {
  msg::RobotGeometry geometry;  ///< calibrated radii and track
  double rad_per_count = 1e-4;  ///< encoder resolution (divsnav_can.h: 1e-4 rad)
  /// A jump larger than this between two samples, per wheel, rad, is not motion but a
  /// firmware restart (counts back at 0) or garbage: the sample re-references the odometry
  /// without moving it. 50 rad in one 10 ms sample would be 500 m/s on a 0.1 m wheel.
  double max_step_rad = 50.0;
};

/// \brief Differential-drive dead reckoning from per-wheel encoder counts.
///
/// Each update() takes both wheels' angles of one encoder sample as wrapping 32-bit counts
/// (the protocol's ENCODER_POSITIONS): the per-wheel step is the difference modulo 2^32, so the
/// counter's wrap never shows; a step larger than max_step_rad is taken as a counter reset and
/// only re-references. The step is integrated exactly along a circular arc.
///
/// pose() is in the frame of the first sample (x forward at start, y left), its heading
/// unwrapped (not limited to ±π).
///
/// distance() is the path length of the base's centre, Σ|Δs|: non-decreasing, so it can be
/// given straight to core::FrameSelector::offer() (driving backwards also counts as travel;
/// turning on the spot does not). signedDistance() is Σ Δs.
///
/// State: unreferenced (no sample yet, or after reset()) → tracking. The first sample only
/// sets the reference. Real-time safe: no allocation, no I/O. Not thread-safe.
class WheelOdometry {
 public:
  explicit WheelOdometry(const WheelOdometryConfig& config = {}) : config_(config) {}

  /// \brief Integrates one encoder sample.
  /// \return false when the sample was taken as a counter reset (or was the first): the pose
  ///         did not move.
  bool update(std::int32_t left_counts, std::int32_t right_counts);

  /// \brief Forgets the reference and zeroes pose and distances (a new origin).
  void reset();
  /// \brief Keeps pose and distances but takes the next sample as the new reference (call it
  /// when the firmware is known to have restarted).
  void rereference() { referenced_ = false; }

  [[nodiscard]] const msg::Pose2& pose() const { return pose_; }
  /// \brief Path length travelled by the centre of the base, metres (non-decreasing).
  [[nodiscard]] double distance() const { return distance_m_; }
  /// \brief Forward minus backward travel, metres.
  [[nodiscard]] double signedDistance() const { return signed_distance_m_; }
  /// \brief Samples taken as counter resets.
  [[nodiscard]] std::uint64_t resets() const { return resets_; }
  [[nodiscard]] const WheelOdometryConfig& config() const { return config_; }

 private:
  WheelOdometryConfig config_;
  bool referenced_ = false;
  std::int32_t left_ref_ = 0;
  std::int32_t right_ref_ = 0;
  msg::Pose2 pose_;
  double distance_m_ = 0.0;
  double signed_distance_m_ = 0.0;
  std::uint64_t resets_ = 0;
};

}  // namespace divsnav::nav
