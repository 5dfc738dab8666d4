#include "device_threads.h"

#include <cstring>

#include "divsnav/common/clock.h"
#include "divsnav/hardware/odometry_receiver.h"
#include "divsnav/nav/diff_drive.h"

namespace divsnav::daemon {

namespace {

constexpr std::int64_t kReopenInterval_ns = 1'000'000'000;

/// Opens a lifecycle device (configure + activate); on failure cleans up.
template <typename Device>
bool open(Device& device) {
  if (device.configure() != hw::Status::kOk) {
    device.cleanup();
    return false;
  }
  if (device.activate() != hw::Status::kOk) {
    device.cleanup();
    return false;
  }
  return true;
}

template <typename Device>
void close(Device& device) {
  (void)device.deactivate();
  device.cleanup();
}

/// Keeps a device open: reopens it at most once per kReopenInterval_ns after a failure.
/// \return true when the device is up.
template <typename Device>
bool ensureOpen(Device& device, DeviceHealth& health, hw::Clock& clock, std::int64_t& next_try_ns,
                const std::atomic<bool>& stop) {
  if (health.up.load(std::memory_order_relaxed)) {
    return true;
  }
  const std::int64_t now = clock.nowNs();
  if (now < next_try_ns) {
    // Sleep a little (in slices, so a stop is seen) before the next try.
    const std::int64_t until = std::min(next_try_ns, now + 100'000'000);
    clock.sleepUntil(until);
    return false;
  }
  next_try_ns = now + kReopenInterval_ns;
  if (stop.load(std::memory_order_acquire) || !open(device)) {
    health.failures.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  health.up.store(true, std::memory_order_release);
  return true;
}

template <typename Device>
void markDown(Device& device, DeviceHealth& health) {
  close(device);
  health.up.store(false, std::memory_order_release);
  health.failures.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

void runCapture(Channels& channels, hw::Camera& camera, hw::Clock& clock, FramePool& pool,
                DeviceHealth& health, int timeout_ms, std::int64_t stall_reopen_ns,
                ParallelWorker* second_estimation) {
  std::int64_t next_try_ns = 0;
  std::int64_t last_good_ns = 0;  // the last frame of the pool's size, or the open
  int held_slot = -1;             // a pool slot taken from the free list, not yet filled
  const auto reopenLater = [&] {
    markDown(camera, health);
    next_try_ns = clock.nowNs() + kReopenInterval_ns;
  };
  while (!channels.stop.load(std::memory_order_acquire)) {
    channels.heartbeats.capture.fetch_add(1, std::memory_order_relaxed);
    if (!health.up.load(std::memory_order_relaxed)) {
      if (!ensureOpen(camera, health, clock, next_try_ns, channels.stop)) {
        continue;
      }
      last_good_ns = clock.nowNs();
    }
    // A free slot of the pool first: the camera converts (or copies) the frame straight into
    // it, the one pass over its pixels. A slot not filled is kept for the next frame (only the
    // estimation thread gives slots back). None free (the estimation thread is behind): the
    // frame is read all the same, to keep the driver's queue moving, and dropped.
    if (held_slot < 0) {
      std::uint8_t free_slot = 0;
      if (channels.free_frames.tryPop(free_slot)) {
        held_slot = free_slot;
      }
    }
    hw::CameraFrame frame{};
    const hw::Status s =
        held_slot >= 0
            ? camera.readInto(frame, timeout_ms,
                              std::span(pool.pixels[static_cast<std::size_t>(held_slot)]))
            : camera.read(frame, timeout_ms);
    if (s == hw::Status::kTimeout) {
      if (clock.nowNs() - last_good_ns > stall_reopen_ns) {
        reopenLater();  // open, but nothing comes: a stalled driver
      }
      continue;
    }
    if (s != hw::Status::kOk) {
      reopenLater();
      continue;
    }
    if (frame.image.width != pool.width || frame.image.height != pool.height) {
      channels.frames_dropped.fetch_add(1, std::memory_order_relaxed);
      reopenLater();  // configured afresh on the next open
      continue;
    }
    const std::int64_t received_ns = clock.nowNs();
    const std::int64_t received_wall_ns = common::monotonicNowNs();
    last_good_ns = received_ns;
    channels.last_frame_ns.store(received_ns, std::memory_order_release);
    if (held_slot < 0 ||
        frame.image.data != pool.pixels[static_cast<std::size_t>(held_slot)].data()) {
      channels.frames_dropped.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    const auto slot = static_cast<std::uint8_t>(held_slot);
    held_slot = -1;
    (void)channels.frames.tryPush(
        PooledFrame{slot, frame.timestamp_ns, received_ns, received_wall_ns, frame.sequence});
    channels.estimation_bell.ring();
    if (second_estimation != nullptr) {
      second_estimation->anticipate();
    }
  }
  if (health.up.load()) {
    close(camera);
    health.up.store(false);
  }
}

void runCanReceive(Channels& channels, hw::CanBus& bus, hw::Clock& /*clock*/,
                   const hw::MotorControllerConfig& link, const nav::WheelOdometryConfig& odometry,
                   DeviceHealth& health, log::FlightRecordQueue* log) {
  // The bus is opened before the threads start and closed after they end: its two roles share
  // it with the command loop, so this thread never runs its lifecycle. A bus that goes away
  // is reconnected by the bus itself (SocketCanBus's receiving role); meanwhile reads time out.
  // The receiver keeps its odometry across outages (the robot did not move back).
  hw::OdometryReceiver receiver(bus, link, odometry);
  if (log != nullptr) {
    receiver.receiver().observeFrames(
        [](void* context, const hw::CanFrame& frame) {
          msg::CanFrameRecord r;
          r.timestamp_ns = frame.timestamp_ns;
          r.id = frame.id;
          r.dlc = frame.dlc;
          r.extended = frame.extended;
          r.error = frame.error;
          std::memcpy(r.data, frame.data.data(), sizeof r.data);
          (void)static_cast<log::FlightRecordQueue*>(context)->push(r);
        },
        log);
  }
  std::int64_t last_observed_ns = 0;
  LinkState state;
  health.up.store(true, std::memory_order_release);
  while (!channels.stop.load(std::memory_order_acquire)) {
    channels.heartbeats.can_receive.fetch_add(1, std::memory_order_relaxed);
    const std::size_t produced = receiver.pollEach(20, [&](const msg::Odometry& o) {
      (void)channels.odometry.tryPush(o);
      if (log != nullptr) {
        (void)log->push(o);
      }
    });
    if (produced > 0) {
      channels.estimation_bell.ring();
    }
    const hw::MotorControllerReceiver& rx = receiver.receiver();
    state.odometry = receiver.latest();
    state.odometry_samples = receiver.samples();
    state.last_heartbeat_ns = rx.status().timestamp_ns;
    state.last_encoder_ns = rx.lastEncoderNs();
    state.bus_off_since_ns = rx.busOffSinceNs();
    state.firmware_state = rx.status().state;
    state.firmware_error_bits = rx.status().error_bits;
    channels.link.write(state);
    const msg::WheelSetpoint& observed = rx.observedSetpoint();
    if (observed.timestamp_ns != 0 && observed.timestamp_ns != last_observed_ns) {
      last_observed_ns = observed.timestamp_ns;
      const msg::VelocityCommand command{
          observed.timestamp_ns, nav::toBodyVelocity(observed.wheel_speed_radps, odometry.geometry),
          msg::CommandSource::kOperator};
      channels.operator_command.write(command);
      if (log != nullptr) {
        (void)log->push(command);
      }
    }
  }
  health.up.store(false, std::memory_order_release);
}

void runStatusLed(Channels& channels, hw::StatusLed& led, hw::LedPattern& pattern,
                  DeviceHealth& health) {
  hw::MonotonicClock wall;
  std::int64_t next_try_ns = 0;
  while (!channels.stop.load(std::memory_order_acquire)) {
    if (!ensureOpen(led, health, wall, next_try_ns, channels.stop)) {
      continue;
    }
    const std::int64_t now = wall.nowNs();
    pattern.set(hw::ledModeFor(channels.mode.load(std::memory_order_acquire)), now);
    if (led.write(pattern.level(now)) != hw::Status::kOk) {
      markDown(led, health);
      continue;
    }
    // Until the pattern changes, but look at the mode at least every 50 ms.
    wall.sleepUntil(std::min(pattern.nextChangeNs(now), now + 50'000'000));
  }
  if (health.up.load()) {
    close(led);
    health.up.store(false);
  }
}

void runButton(Channels& channels, hw::Button& button, DeviceHealth& health) {
  hw::MonotonicClock wall;
  std::int64_t next_try_ns = 0;
  while (!channels.stop.load(std::memory_order_acquire)) {
    if (!ensureOpen(button, health, wall, next_try_ns, channels.stop)) {
      continue;
    }
    hw::ButtonEvent event;
    const hw::Status s = button.read(event, 100);
    if (s == hw::Status::kOk) {
      (void)channels.buttons.tryPush(event);
    } else if (s != hw::Status::kTimeout) {
      markDown(button, health);
    }
  }
  if (health.up.load()) {
    close(button);
    health.up.store(false);
  }
}

}  // namespace divsnav::daemon
