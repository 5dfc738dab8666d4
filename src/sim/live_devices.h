#pragma once

// Private to the simulator (src/sim): the backends of the live robot (live_robot.h) and what
// they share with its world thread. The world thread produces into lock-free SPSC rings and
// wakes blocked readers through a futex (it stands in for the kernel); nothing here allocates
// after configure().

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "divsnav/hardware/button.h"
#include "divsnav/hardware/camera.h"
#include "divsnav/hardware/can_bus.h"
#include "divsnav/pipeline/spsc_ring.h"
#include "divsnav/sim/live_clock.h"

namespace divsnav::sim::live {

/// \brief A futex word that a producer bumps after publishing and a consumer sleeps on: the
/// consumer reads epoch(), checks its condition, and wait()s with that epoch, which returns at
/// once when the producer has notified since (no lost wake-up). notify() makes a system call
/// only while somebody waits. Any threads; no allocation.
class WaitWord {
 public:
  [[nodiscard]] std::uint32_t epoch() const { return word_.load(std::memory_order_seq_cst); }
  void notify();
  /// \brief Sleeps until the word moves on from \a seen or CLOCK_MONOTONIC reaches
  /// \a wall_deadline_ns (< 0: no limit); may return early (spuriously, on signals).
  void wait(std::uint32_t seen, std::int64_t wall_deadline_ns);

 private:
  std::atomic<std::uint32_t> word_{0};
  std::atomic<int> waiters_{0};
};

inline constexpr std::size_t kToHostFrames = 1024;
inline constexpr std::size_t kFromHostFrames = 256;
inline constexpr std::size_t kCameraBuffers = 4;
inline constexpr std::size_t kButtonEvents = 16;

/// \brief The CAN bus between the daemon and the world thread.
struct CanShared {
  pipeline::SpscRing<hw::CanFrame, kToHostFrames> to_host;      ///< world → bus reader
  pipeline::SpscRing<hw::CanFrame, kFromHostFrames> from_host;  ///< bus writer → world
  WaitWord to_host_word;
  std::atomic<bool> active{false};   ///< the host side listens (frames are delivered)
  std::atomic<bool> bus_off{false};  ///< the host's controller is off the bus
};

/// \brief Who has a camera buffer.
enum class BufferState : std::uint8_t { kFree, kFilling, kQueued, kHeld };

/// \brief A rendered frame waiting for the camera reader.
struct FrameSlot {
  std::uint32_t buffer = 0;
  std::int64_t timestamp_ns = 0;
  std::uint64_t sequence = 0;
};

/// \brief The camera's buffer pool and hand-over. The pool is allocated by the first
/// configure() (before streaming is ever set) and lives as long as the robot, so the world
/// may touch it whenever it has claimed a buffer while streaming.
struct CameraShared {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pool;  ///< kCameraBuffers × width × height
  std::array<std::atomic<BufferState>, kCameraBuffers> state{};
  pipeline::SpscRing<FrameSlot, kCameraBuffers> frames;  ///< world → camera reader
  WaitWord word;
  std::atomic<bool> streaming{false};
  std::atomic<std::uint32_t> activations{0};  ///< the world restarts its frame times on a change

  [[nodiscard]] std::uint8_t* buffer(std::size_t i) {
    return pool.data() + i * static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
};

/// \brief The button's hand-over.
struct ButtonShared {
  pipeline::SpscRing<hw::ButtonEvent, kButtonEvents> presses;  ///< world → button reader
  WaitWord word;
  std::atomic<bool> active{false};
};

/// \brief hw::CanBus of the live robot (see LiveRobot): one reader thread and one writer
/// thread, concurrently.
class LiveCanBus final : public hw::CanBus {
 public:
  LiveCanBus(LiveClock& clock, CanShared& shared);
  [[nodiscard]] hw::Status configure() override;
  [[nodiscard]] hw::Status activate() override;
  [[nodiscard]] hw::Status read(hw::CanFrame& frame, int timeout_ms) override;
  [[nodiscard]] hw::Status write(const hw::CanFrame& frame) override;
  [[nodiscard]] hw::Status deactivate() override;
  void cleanup() override;
  [[nodiscard]] const std::string& lastError() const override { return error_; }
  [[nodiscard]] const std::string& lastWriteError() const override { return write_error_; }

 private:
  [[nodiscard]] hw::Status fail(const char* what);
  [[nodiscard]] hw::Status failWrite(const char* what);

  LiveClock& clock_;
  CanShared& shared_;
  hw::Lifecycle lifecycle_ = hw::Lifecycle::kUnconfigured;
  std::string error_;
  std::string write_error_;
};

/// \brief hw::Camera of the live robot (see LiveRobot): one reader thread.
class LiveCamera final : public hw::Camera {
 public:
  LiveCamera(LiveClock& clock, CameraShared& shared, int width, int height);
  [[nodiscard]] hw::Status configure() override;
  [[nodiscard]] hw::Status activate() override;
  [[nodiscard]] hw::Status read(hw::CameraFrame& frame, int timeout_ms) override;
  [[nodiscard]] hw::Status deactivate() override;
  void cleanup() override;
  [[nodiscard]] int width() const override { return width_; }
  [[nodiscard]] int height() const override { return height_; }
  [[nodiscard]] const std::string& lastError() const override { return error_; }

 private:
  [[nodiscard]] hw::Status fail(const char* what);
  void releaseHeld();
  void drainQueued();

  LiveClock& clock_;
  CameraShared& shared_;
  int width_;
  int height_;
  int held_ = -1;  ///< the buffer the last read() returned
  hw::Lifecycle lifecycle_ = hw::Lifecycle::kUnconfigured;
  std::string error_;
};

/// \brief hw::Button of the live robot (see LiveRobot): one reader thread.
class LiveButton final : public hw::Button {
 public:
  LiveButton(LiveClock& clock, ButtonShared& shared);
  [[nodiscard]] hw::Status configure() override;
  [[nodiscard]] hw::Status activate() override;
  [[nodiscard]] hw::Status read(hw::ButtonEvent& event, int timeout_ms) override;
  [[nodiscard]] hw::Status deactivate() override;
  void cleanup() override;
  [[nodiscard]] const std::string& lastError() const override { return error_; }

 private:
  [[nodiscard]] hw::Status fail(const char* what);

  LiveClock& clock_;
  ButtonShared& shared_;
  hw::Lifecycle lifecycle_ = hw::Lifecycle::kUnconfigured;
  std::string error_;
};

}  // namespace divsnav::sim::live
