#include "live_devices.h"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <climits>

#include "divsnav/common/clock.h"

namespace divsnav::sim::live {

namespace {

constexpr std::size_t kErrorCapacity = 128;

/// Waits, for up to \a timeout_ms of simulated time (< 0: no limit; 0: one look), until
/// \a try_once() returns true, sleeping on \a word between looks.
template <typename TryOnce>
hw::Status waitFor(const LiveClock& clock, WaitWord& word, int timeout_ms, TryOnce&& try_once) {
  if (try_once()) {
    return hw::Status::kOk;
  }
  if (timeout_ms == 0) {
    return hw::Status::kTimeout;
  }
  const bool forever = timeout_ms < 0;
  const std::int64_t deadline_ns =
      forever ? 0 : clock.nowNs() + static_cast<std::int64_t>(timeout_ms) * 1'000'000;
  for (;;) {
    const std::uint32_t seen = word.epoch();
    if (try_once()) {
      return hw::Status::kOk;
    }
    std::int64_t wall_ns = -1;
    if (!forever) {
      if (clock.nowNs() >= deadline_ns) {
        return hw::Status::kTimeout;
      }
      wall_ns = clock.wakeDeadlineNs(deadline_ns);  // soon again while the world holds it back
    }
    word.wait(seen, wall_ns);
  }
}

}  // namespace

void WaitWord::notify() {
  word_.fetch_add(1, std::memory_order_seq_cst);
  if (waiters_.load(std::memory_order_seq_cst) > 0) {
    ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word_), FUTEX_WAKE_PRIVATE, INT_MAX,
              nullptr, nullptr, 0);
  }
}

void WaitWord::wait(std::uint32_t seen, std::int64_t wall_deadline_ns) {
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  if (word_.load(std::memory_order_seq_cst) == seen) {
    timespec deadline{};
    timespec* timeout = nullptr;
    if (wall_deadline_ns >= 0) {
      deadline.tv_sec = static_cast<time_t>(wall_deadline_ns / 1'000'000'000);
      deadline.tv_nsec = static_cast<long>(wall_deadline_ns % 1'000'000'000);
      timeout = &deadline;
    }
    // FUTEX_WAIT_BITSET takes an absolute CLOCK_MONOTONIC deadline. EAGAIN (the word moved
    // on), EINTR and ETIMEDOUT all mean "look again": the caller does.
    ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word_), FUTEX_WAIT_BITSET_PRIVATE, seen,
              timeout, nullptr, FUTEX_BITSET_MATCH_ANY);
  }
  waiters_.fetch_sub(1, std::memory_order_seq_cst);
}

// --- CAN bus -------------------------------------------------------------------------------

LiveCanBus::LiveCanBus(LiveClock& clock, CanShared& shared) : clock_(clock), shared_(shared) {
  error_.reserve(kErrorCapacity);
  write_error_.reserve(kErrorCapacity);
}

hw::Status LiveCanBus::fail(const char* what) {
  error_.assign("sim CAN bus: ");
  error_.append(what);
  return hw::Status::kError;
}

hw::Status LiveCanBus::failWrite(const char* what) {
  write_error_.assign("sim CAN bus: ");
  write_error_.append(what);
  return hw::Status::kError;
}

hw::Status LiveCanBus::configure() {
  if (lifecycle_ != hw::Lifecycle::kUnconfigured) {
    return fail("configure() called twice");
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

hw::Status LiveCanBus::activate() {
  if (lifecycle_ != hw::Lifecycle::kInactive) {
    return fail("activate() needs a configured, inactive bus");
  }
  // Frames queued before are from a bus nobody listened to: gone, as on SocketCAN.
  hw::CanFrame stale;
  while (shared_.to_host.tryPop(stale)) {
  }
  shared_.active.store(true, std::memory_order_release);
  lifecycle_ = hw::Lifecycle::kActive;
  return hw::Status::kOk;
}

hw::Status LiveCanBus::read(hw::CanFrame& frame, int timeout_ms) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("read() on an inactive bus");
  }
  return waitFor(clock_, shared_.to_host_word, timeout_ms,
                 [&] { return shared_.to_host.tryPop(frame); });
}

hw::Status LiveCanBus::write(const hw::CanFrame& frame) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return failWrite("write() on an inactive bus");
  }
  if (frame.dlc > 8) {
    return failWrite("frame with a DLC above 8");
  }
  if (shared_.bus_off.load(std::memory_order_acquire)) {
    return failWrite("bus-off");
  }
  hw::CanFrame stamped = frame;
  stamped.timestamp_ns = clock_.nowNs();
  if (!shared_.from_host.tryPush(stamped)) {
    return failWrite("transmit queue full");
  }
  return hw::Status::kOk;
}

hw::Status LiveCanBus::deactivate() {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("deactivate() on an inactive bus");
  }
  shared_.active.store(false, std::memory_order_release);
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

void LiveCanBus::cleanup() {
  shared_.active.store(false, std::memory_order_release);
  lifecycle_ = hw::Lifecycle::kUnconfigured;
}

// --- Camera --------------------------------------------------------------------------------

LiveCamera::LiveCamera(LiveClock& clock, CameraShared& shared, int width, int height)
    : clock_(clock), shared_(shared), width_(width), height_(height) {
  error_.reserve(kErrorCapacity);
}

hw::Status LiveCamera::fail(const char* what) {
  error_.assign("sim camera: ");
  error_.append(what);
  return hw::Status::kError;
}

hw::Status LiveCamera::configure() {
  if (lifecycle_ != hw::Lifecycle::kUnconfigured) {
    return fail("configure() called twice");
  }
  if (shared_.pool.empty()) {
    // Before streaming was ever set: the world has never looked at the pool.
    shared_.width = width_;
    shared_.height = height_;
    shared_.pool.assign(
        kCameraBuffers * static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0);
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

void LiveCamera::releaseHeld() {
  if (held_ >= 0) {
    shared_.state[static_cast<std::size_t>(held_)].store(BufferState::kFree,
                                                         std::memory_order_release);
    held_ = -1;
  }
}

void LiveCamera::drainQueued() {
  FrameSlot slot;
  while (shared_.frames.tryPop(slot)) {
    shared_.state[slot.buffer].store(BufferState::kFree, std::memory_order_release);
  }
}

hw::Status LiveCamera::activate() {
  if (lifecycle_ != hw::Lifecycle::kInactive) {
    return fail("activate() needs a configured, inactive camera");
  }
  drainQueued();  // frames of an earlier stream
  shared_.activations.fetch_add(1, std::memory_order_relaxed);
  shared_.streaming.store(true, std::memory_order_seq_cst);
  lifecycle_ = hw::Lifecycle::kActive;
  return hw::Status::kOk;
}

hw::Status LiveCamera::read(hw::CameraFrame& frame, int timeout_ms) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("read() on an inactive camera");
  }
  releaseHeld();  // the previous frame is the reader's no more, as V4L2's QBUF
  FrameSlot slot;
  const hw::Status s =
      waitFor(clock_, shared_.word, timeout_ms, [&] { return shared_.frames.tryPop(slot); });
  if (s != hw::Status::kOk) {
    return s;
  }
  shared_.state[slot.buffer].store(BufferState::kHeld, std::memory_order_relaxed);
  held_ = static_cast<int>(slot.buffer);
  frame.image = core::ImageView{shared_.buffer(slot.buffer), width_, height_, width_};
  frame.timestamp_ns = slot.timestamp_ns;
  frame.sequence = slot.sequence;
  return hw::Status::kOk;
}

hw::Status LiveCamera::deactivate() {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("deactivate() on an inactive camera");
  }
  shared_.streaming.store(false, std::memory_order_seq_cst);
  releaseHeld();
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

void LiveCamera::cleanup() {
  if (lifecycle_ == hw::Lifecycle::kActive) {
    (void)deactivate();
  }
  // The pool stays (the world may be finishing a frame into it); configure() reuses it.
  lifecycle_ = hw::Lifecycle::kUnconfigured;
}

// --- Button --------------------------------------------------------------------------------

LiveButton::LiveButton(LiveClock& clock, ButtonShared& shared) : clock_(clock), shared_(shared) {
  error_.reserve(kErrorCapacity);
}

hw::Status LiveButton::fail(const char* what) {
  error_.assign("sim button: ");
  error_.append(what);
  return hw::Status::kError;
}

hw::Status LiveButton::configure() {
  if (lifecycle_ != hw::Lifecycle::kUnconfigured) {
    return fail("configure while configured");
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

hw::Status LiveButton::activate() {
  if (lifecycle_ != hw::Lifecycle::kInactive) {
    return fail("activate before configure");
  }
  hw::ButtonEvent stale;
  while (shared_.presses.tryPop(stale)) {
  }
  shared_.active.store(true, std::memory_order_release);
  lifecycle_ = hw::Lifecycle::kActive;
  return hw::Status::kOk;
}

hw::Status LiveButton::read(hw::ButtonEvent& event, int timeout_ms) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("read while not active");
  }
  return waitFor(clock_, shared_.word, timeout_ms, [&] { return shared_.presses.tryPop(event); });
}

hw::Status LiveButton::deactivate() {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("deactivate while inactive");
  }
  shared_.active.store(false, std::memory_order_release);
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

void LiveButton::cleanup() {
  shared_.active.store(false, std::memory_order_release);
  lifecycle_ = hw::Lifecycle::kUnconfigured;
}

}  // namespace divsnav::sim::live
