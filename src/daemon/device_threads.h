#pragma once
// The daemon's device threads: each owns one device (the camera, the CAN bus's receiving role,
// the button), blocks on it with a timeout, and hands what it read over through Channels.
// A device that fails or goes away is reopened once a second; the faults it causes are the
// command loop's to see (stale inputs), and the control thread reads DeviceHealth to log.

#include <atomic>
#include <cstdint>

#include "daemon_channels.h"
#include "divsnav/hardware/button.h"
#include "divsnav/hardware/camera.h"
#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/clock.h"
#include "divsnav/hardware/led_pattern.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/hardware/status_led.h"
#include "divsnav/log/flight_record.h"
#include "divsnav/msg/geometry.h"
#include "divsnav/nav/wheel_odometry.h"
#include "estimation_worker.h"
#include "parallel_worker.h"

namespace divsnav::daemon {

/// \brief What a device thread reports about its device (written by it, read by the control
/// thread for logs and status). Static sentences only.
struct DeviceHealth {
  std::atomic<bool> up{false};             ///< configured and active
  std::atomic<std::uint64_t> failures{0};  ///< open/read failures since the start
};

/// \brief Capture: camera frames → frame pool → estimation; the frame time for staleness.
///
/// Only a frame of the pool's size counts as a frame (channels.last_frame_ns): a camera that
/// delivers another size is useless, so it is dropped (channels.frames_dropped), the camera is
/// closed and opened again (configured afresh) — meanwhile camera_stale stops the robot. A
/// camera that is open but delivers nothing for \a stall_reopen_ns (a stalled driver) is
/// closed and opened again the same way. Reopens are tried once a second, forever.
/// Real-time safe after the device is up (the copy into the pool is the one copy per frame).
/// With \a second_estimation, each frame handed over is anticipated there
/// (ParallelWorker::anticipate()), after the estimation thread is rung: the frame's floor piece
/// then finds that thread awake, and the futex wake is this thread's, not the frame's.
void runCapture(Channels& channels, hw::Camera& camera, hw::Clock& clock, FramePool& pool,
                DeviceHealth& health, int timeout_ms, std::int64_t stall_reopen_ns,
                ParallelWorker* second_estimation = nullptr);

/// \brief CAN receive: encoder samples → odometry (estimation ring, link slot); heartbeats and
/// bus-off → link slot; another commander's set-points → the operator command (teach). With
/// \a log, every frame read, odometry sample and operator command also goes to the flight
/// recorder.
void runCanReceive(Channels& channels, hw::CanBus& bus, hw::Clock& clock,
                   const hw::MotorControllerConfig& link, const nav::WheelOdometryConfig& odometry,
                   DeviceHealth& health, log::FlightRecordQueue* log = nullptr);

/// \brief Status LED: shows the command loop's mode (hw::ledModeFor: off idle, slow blink
/// teaching, on replaying, short flash paused, fast blink fault), sleeping until the pattern's
/// next change. Not on the real-time path (it only reads the mode).
void runStatusLed(Channels& channels, hw::StatusLed& led, hw::LedPattern& pattern,
                  DeviceHealth& health);

/// \brief Button: debounced presses → control thread.
void runButton(Channels& channels, hw::Button& button, DeviceHealth& health);

}  // namespace divsnav::daemon
