#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/status.h"

namespace divsnav::sim {

/// \brief A bounded FIFO of CAN frames (fixed capacity, no allocation). Not thread-safe.
class CanFrameQueue {
 public:
  static constexpr std::size_t kCapacity = 256;
  /// \brief Appends \a frame. \return false (frame dropped, counted) when full.
  bool push(const hw::CanFrame& frame);
  /// \brief Takes the oldest frame. \return false when empty.
  bool pop(hw::CanFrame& frame);
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }
  void clear() { head_ = size_ = 0; }

 private:
  std::array<hw::CanFrame, kCapacity> frames_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t dropped_ = 0;
};

/// \brief An in-process CAN bus between the host (the navigation side, through hw::CanBus)
/// and the simulated firmware (which calls the firmware-side methods).
///
/// The host side follows the hw::CanBus lifecycle: frames are accepted only while active;
/// read() never blocks (the simulation is stepped, so a timeout means "nothing yet" and
/// returns kTimeout at once). Frames the firmware sends while the host is not active are
/// dropped as on a real bus with no listener. Everything is single-threaded and allocation-free.
class SimCanBus final : public hw::CanBus {
 public:
  SimCanBus() = default;
  SimCanBus(const SimCanBus&) = delete;
  SimCanBus& operator=(const SimCanBus&) = delete;

  // hw::CanBus (host side).
  [[nodiscard]] hw::Status configure() override;
  [[nodiscard]] hw::Status activate() override;
  [[nodiscard]] hw::Status read(hw::CanFrame& frame, int timeout_ms) override;
  [[nodiscard]] hw::Status write(const hw::CanFrame& frame) override;
  [[nodiscard]] hw::Status deactivate() override;
  void cleanup() override;
  [[nodiscard]] const std::string& lastError() const override { return last_error_; }

  // Firmware side.
  /// \brief Takes the oldest frame the host wrote. \return false when none is waiting.
  bool popFromHost(hw::CanFrame& frame) { return to_firmware_.pop(frame); }
  /// \brief Delivers a frame the firmware sent to the host (dropped unless active).
  void pushToHost(const hw::CanFrame& frame);

  [[nodiscard]] hw::Lifecycle lifecycle() const { return lifecycle_; }
  /// \brief Frames dropped because a queue was full or nobody listened.
  [[nodiscard]] std::uint64_t dropped() const {
    return to_host_.dropped() + to_firmware_.dropped() + unheard_;
  }

 private:
  hw::Lifecycle lifecycle_ = hw::Lifecycle::kUnconfigured;
  CanFrameQueue to_host_;
  CanFrameQueue to_firmware_;
  std::uint64_t unheard_ = 0;
  std::string last_error_;
};

}  // namespace divsnav::sim
