#pragma once

#include <cstddef>
#include <cstdint>

#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/msg/messages.h"
#include "divsnav/nav/odometry_history.h"
#include "divsnav/nav/wheel_odometry.h"

namespace divsnav::hw {

/// \brief The receiving half of the host's link to the drive base: motor-controller frames
/// from a CanBus → encoder samples → dead reckoning (nav::WheelOdometry) → msg::Odometry.
///
/// Every encoder sample becomes one msg::Odometry, stamped with the sample's receive time,
/// its heading wrapped to (−π, π]; the first sample (or one taken as a counter reset) sets
/// the reference and repeats the previous pose. The daemon's CAN receive thread and the
/// simulator's lockstep loop run it alike.
///
/// Thread safety: owned by one thread (the CAN receive thread). It shares nothing mutable
/// with WheelCommandSender, which may transmit on the same bus from the command loop. Real-
/// time safe: no allocation, lock or log; I/O only through bus.read().
class OdometryReceiver {
 public:
  /// \brief Borrows \a bus (must outlive this); no I/O.
  OdometryReceiver(CanBus& bus, const MotorControllerConfig& link,
                   const nav::WheelOdometryConfig& odometry);
  OdometryReceiver(const OdometryReceiver&) = delete;
  OdometryReceiver& operator=(const OdometryReceiver&) = delete;
  ~OdometryReceiver() = default;
  OdometryReceiver(OdometryReceiver&&) = delete;
  OdometryReceiver& operator=(OdometryReceiver&&) = delete;

  /// \brief Handles the frames the bus holds (waiting up to \a timeout_ms for the first, then
  /// taking every one already queued) and turns every encoder sample into odometry, pushed
  /// into \a history when it is not null. Real-time safe.
  /// \return the number of odometry samples produced.
  std::size_t poll(int timeout_ms, nav::OdometryHistory* history = nullptr);
  /// \brief As poll(), handing every odometry sample to \a on_sample(const msg::Odometry&)
  /// instead (the daemon's CAN receive thread passes each to the estimation thread). Real-time
  /// safe when \a on_sample is.
  template <typename OnSample>
  std::size_t pollEach(int timeout_ms, OnSample&& on_sample) {
    readFrames(timeout_ms);
    std::size_t produced = 0;
    EncoderSample sample;
    while (receiver_.popEncoderSample(sample)) {
      on_sample(integrate(sample));
      ++produced;
    }
    return produced;
  }

  /// \brief The newest odometry sample (zeros before the first).
  [[nodiscard]] const msg::Odometry& latest() const { return latest_; }
  /// \brief Odometry samples produced since construction.
  [[nodiscard]] std::uint64_t samples() const { return samples_; }
  /// \brief Heartbeats, encoder silence, bus-off: MotorControllerReceiver::health().
  [[nodiscard]] MotorControllerHealth health(std::int64_t now_ns) const {
    return receiver_.health(now_ns);
  }
  [[nodiscard]] const MotorControllerReceiver& receiver() const { return receiver_; }
  [[nodiscard]] MotorControllerReceiver& receiver() { return receiver_; }
  [[nodiscard]] const nav::WheelOdometry& wheelOdometry() const { return odometry_; }

 private:
  // Handles the frames the bus holds, waiting up to timeout_ms for the first.
  void readFrames(int timeout_ms);
  // Dead-reckons one encoder sample into latest_.
  const msg::Odometry& integrate(const EncoderSample& sample);

  MotorControllerReceiver receiver_;
  nav::WheelOdometry odometry_;
  msg::Odometry latest_;
  std::uint64_t samples_ = 0;
};

}  // namespace divsnav::hw
