#pragma once

// A taught straight route of synthetic frames and a tiny unicycle to replay it on.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "divsnav/core/params.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/nav/replay_controller.h"
#include "divsnav/nav/route.h"
#include "divsnav/nav/teach_recorder.h"
#include "synthetic_sequence.h"

namespace divsnav::nav::test {

constexpr double kFrameSpacing_m = 0.02;  // frames 2 cm apart, every one selected (q = 1.5 cm)
constexpr int kColumnsPerBin = 2;         // SyntheticSequence::kWidth / d

/// The odometry of the taught drive's \a k-th frame: along x at 0.3 m/s, kFrameSpacing_m apart.
inline msg::Odometry taughtOdometry(int k) {
  const double d = kFrameSpacing_m * k;
  return msg::Odometry{static_cast<std::int64_t>(d / 0.3 * 1e9), d, msg::Pose2{d, 0.0, 0.0}};
}

/// Teaches \a frames synthetic frames along x at 0.3 m/s (taughtOdometry()); \a turn(distance)
/// gives the taught turn rate (the pose stays on x: only the commanded profile carries the
/// turn).
template <typename Turn>
Route teachStraight(const core::DivsParams& divs, const NavParams& nav, int frames, Turn&& turn) {
  TeachRecorder recorder;
  if (recorder.configure(divs, nav, SyntheticSequence::kWidth, SyntheticSequence::kHeight,
                         static_cast<std::size_t>(frames) + 10)) {
    return {};
  }
  SyntheticSequence sequence;
  recorder.start(msg::Odometry{});
  for (int k = 0; k < frames; ++k) {
    const msg::Odometry odometry = taughtOdometry(k);
    (void)recorder.offer(sequence.frame(k, 0), odometry,
                         msg::Twist{0.3, turn(odometry.distance_m)});
  }
  return recorder.takeRoute();
}

/// Configures \a controller for the synthetic frames and starts it on \a route from rest.
inline ::testing::AssertionResult configureAndStart(ReplayController& controller,
                                                    const core::DivsParams& divs,
                                                    const NavParams& nav, const Route& route) {
  if (auto error =
          controller.configure(divs, nav, SyntheticSequence::kWidth, SyntheticSequence::kHeight)) {
    return ::testing::AssertionFailure() << "configure: " << *error;
  }
  if (!controller.start(&route, {})) {
    return ::testing::AssertionFailure() << "start: " << controller.startRefusal();
  }
  return ::testing::AssertionSuccess();
}

/// What the replay camera delivers instead of the scene.
enum class CameraFault {
  kNone,
  kFrozen,  ///< the last good frame, again and again (a stalled camera)
  kBlank,   ///< a uniform frame (lens cap, darkness, saturation)
};

/// Integrates a unicycle at \a c for 10 ms (midpoint heading), the ticks of the replay tests.
inline void integrateUnicycle(msg::Odometry& odometry, const msg::Twist& c) {
  const double dt = 0.01;
  const double mid = odometry.pose.theta_rad + 0.5 * c.angular_radps * dt;
  odometry.pose.x_m += c.linear_mps * dt * std::cos(mid);
  odometry.pose.y_m += c.linear_mps * dt * std::sin(mid);
  odometry.pose.theta_rad += c.angular_radps * dt;
  odometry.distance_m += std::abs(c.linear_mps) * dt;
  odometry.timestamp_ns += 10'000'000;
}

/// A unicycle integrating the controller's commands; frames are offered every 2 cm of travel
/// as frame index = distance / 2 cm of the taught sequence, moved by \a shift_px.
class ReplayDriver {
 public:
  ReplayDriver(ReplayController& controller, int shift_px)
      : controller_(controller), shift_px_(shift_px) {}

  /// Advances 10 ms: command, integrate, maybe a frame. \return the frame info (selected false
  /// when no frame was due).
  ReplayFrameInfo tick() {
    const msg::Twist c = controller_.command(odometry_);
    last_command_ = c;
    integrateUnicycle(odometry_, c);
    ReplayFrameInfo info;
    if (odometry_.distance_m >= next_frame_m_) {
      next_frame_m_ += kFrameSpacing_m;
      const int k = static_cast<int>(std::lround(odometry_.distance_m / kFrameSpacing_m));
      if (fault_ == CameraFault::kNone) {
        frozen_k_ = k;
      }
      if (fault_ == CameraFault::kBlank) {
        blank_.assign(
            static_cast<std::size_t>(SyntheticSequence::kWidth) * SyntheticSequence::kHeight, 200);
        info = controller_.onFrame(
            core::ImageView{blank_.data(), SyntheticSequence::kWidth, SyntheticSequence::kHeight,
                            SyntheticSequence::kWidth},
            odometry_);
      } else {
        info = controller_.onFrame(sequence_.frame(frozen_k_, shift_px_), odometry_);
      }
    }
    return info;
  }
  void setShift(int shift_px) { shift_px_ = shift_px; }
  void setFault(CameraFault fault) { fault_ = fault; }
  const msg::Odometry& odometry() const { return odometry_; }
  const msg::Twist& lastCommand() const { return last_command_; }

 private:
  ReplayController& controller_;
  int shift_px_;
  SyntheticSequence sequence_;
  msg::Odometry odometry_{};
  double next_frame_m_ = 0.0;
  msg::Twist last_command_{};
  CameraFault fault_ = CameraFault::kNone;
  int frozen_k_ = 0;
  std::vector<std::uint8_t> blank_;
};

}  // namespace divsnav::nav::test
