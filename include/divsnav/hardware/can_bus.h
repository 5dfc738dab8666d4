#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "divsnav/hardware/status.h"

namespace divsnav::hw {

/// \brief One classic CAN frame (11- or 29-bit id, up to 8 data bytes).
struct CanFrame {
  std::uint32_t id = 0;   ///< identifier without flag bits
  bool extended = false;  ///< 29-bit identifier
  bool error = false;     ///< an error frame (id holds the CAN_ERR_* class bits)
  std::uint8_t dlc = 0;   ///< data length, 0 … 8
  std::array<std::uint8_t, 8> data{};
  std::int64_t timestamp_ns = 0;  ///< receive time, CLOCK_MONOTONIC, nanoseconds
};

/// \brief A CAN bus: SocketCAN on the robot, an in-process bus to the firmware model in the
/// simulator. Lifecycle as Lifecycle; read() and write() are real-time safe.
///
/// Thread safety is per implementation: SocketCanBus lets one thread read() while another
/// write()s (the daemon's CAN receive thread and command loop); SimCanBus is used by one
/// thread (the lockstep simulator). Lifecycle calls never run concurrently with anything.
class CanBus {
 public:
  CanBus() = default;
  virtual ~CanBus() = default;
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;
  CanBus(CanBus&&) = delete;
  CanBus& operator=(CanBus&&) = delete;
  [[nodiscard]] virtual Status configure() = 0;
  [[nodiscard]] virtual Status activate() = 0;
  /// \brief Waits up to \a timeout_ms for a frame (0: poll).
  [[nodiscard]] virtual Status read(CanFrame& frame, int timeout_ms) = 0;
  /// \brief Queues \a frame for transmission without blocking.
  [[nodiscard]] virtual Status write(const CanFrame& frame) = 0;
  [[nodiscard]] virtual Status deactivate() = 0;
  virtual void cleanup() = 0;
  /// \brief Why the last failing call failed (for a bus with two roles: the receiving one's).
  [[nodiscard]] virtual const std::string& lastError() const = 0;
  /// \brief Why the last failing write() failed (default: lastError()).
  [[nodiscard]] virtual const std::string& lastWriteError() const { return lastError(); }
};

}  // namespace divsnav::hw
