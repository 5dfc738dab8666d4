#pragma once

namespace divsnav::hw {

/// \brief Outcome of a hardware call (ros2_control's return_type, plus the device events a
/// robot sees). Calls never throw; the caller decides what an outcome means and logs it.
enum class Status {
  kOk,            ///< done
  kTimeout,       ///< nothing arrived within the timeout (a stall when it persists)
  kDisconnected,  ///< the device went away (ENODEV, interface down); reconfigure to recover
  kError,         ///< any other failure; lastError() says what
};

/// \brief Lifecycle of every hardware backend, as ros2_control's hardware components:
/// unconfigured →configure()→ inactive →activate()→ active →deactivate()→ inactive
/// →cleanup()→ unconfigured. Constructors do no I/O; configure() opens devices; read/write
/// calls are accepted only while active.
enum class Lifecycle { kUnconfigured, kInactive, kActive };

}  // namespace divsnav::hw
