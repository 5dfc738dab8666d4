#pragma once

#include <array>
#include <cstdint>

#include "divsnav/msg/messages.h"

namespace divsnav::daemon {

/// \brief Staleness limits of the daemon's inputs, nanoseconds.
struct FaultLimits {
  std::int64_t camera_stale_ns = 300'000'000;       ///< no camera frame for this long
  std::int64_t odometry_stale_ns = 100'000'000;     ///< no encoder sample for this long
  std::int64_t heartbeat_timeout_ns = 300'000'000;  ///< no firmware heartbeat for this long
  /// After start(), an input never heard counts as stale only once this much time has passed.
  std::int64_t startup_grace_ns = 2'000'000'000;
  /// Replaying: no usable drift estimate for this long (while driving) is low confidence.
  std::int64_t low_confidence_ns = 3'000'000'000;
};

/// \brief What the fault monitor looks at, once per command-loop tick. Times are the daemon
/// clock's nanoseconds; 0 means never.
struct FaultInputs {
  std::int64_t now_ns = 0;
  std::int64_t last_frame_ns = 0;      ///< when the last camera frame was received
  std::int64_t last_odometry_ns = 0;   ///< receive time of the last encoder sample
  std::int64_t last_heartbeat_ns = 0;  ///< receive time of the last firmware heartbeat
  std::int64_t bus_off_since_ns = 0;   ///< the CAN controller is bus-off since (0: it is not)
  /// The estimation stage raised its low-confidence fault (distance without a usable estimate).
  bool low_confidence_distance = false;
  /// Replaying and driving: time of the last usable estimate, or of the (re)start of driving.
  std::int64_t last_usable_estimate_ns = 0;
  bool replay_driving = false;  ///< the low-confidence time limit applies (replaying, moving)
};

/// \brief The safety stage's fault detection: turns input ages into the faults of DESIGN.md §4
/// (camera_stale, odometry_stale, heartbeat_lost, bus_off, low_confidence), each with its
/// onset — the moment the condition began (e.g. the last frame's time plus the stale limit),
/// not the moment it was noticed — and a reason sentence.
///
/// Device faults clear by themselves when their input returns (fresh again); low_confidence is
/// latched until clearLatched() (the robot stands still in fault, so no new estimate could
/// clear it). Pure logic: no clock, no I/O, no allocation; real-time safe. Not thread-safe.
class FaultMonitor {
 public:
  static constexpr std::size_t kKinds = 5;

  explicit FaultMonitor(FaultLimits limits = {}) : limits_(limits) {}
  /// \brief Begins watching at \a now_ns (the start-up grace runs from here); no fault active.
  void start(std::int64_t now_ns);
  /// \brief Updates the active faults. \return the kinds raised by this call, as a bit mask
  /// (bit k: FaultKind k).
  std::uint32_t evaluate(const FaultInputs& in);
  /// \brief Clears latched faults (low_confidence). Device faults stay while their cause does.
  void clearLatched();
  [[nodiscard]] bool active(msg::FaultKind kind) const { return (active_ & bit(kind)) != 0; }
  [[nodiscard]] std::uint32_t activeMask() const { return active_; }
  [[nodiscard]] bool any() const { return active_ != 0; }
  /// \brief Onset of the active fault \a kind, ns.
  [[nodiscard]] std::int64_t onsetNs(msg::FaultKind kind) const { return onset_ns_[index(kind)]; }
  /// \brief Why \a kind is active: a static sentence.
  [[nodiscard]] const char* reason(msg::FaultKind kind) const { return reason_[index(kind)]; }
  [[nodiscard]] const FaultLimits& limits() const { return limits_; }

  [[nodiscard]] static constexpr std::uint32_t bit(msg::FaultKind kind) {
    return 1U << static_cast<unsigned>(kind);
  }

 private:
  static constexpr std::size_t index(msg::FaultKind kind) { return static_cast<std::size_t>(kind); }
  // Raises or clears one kind; \return true when this call raised it.
  bool set(msg::FaultKind kind, bool on, std::int64_t onset_ns, const char* reason);
  // Onset of "no input for longer than limit": the last input plus the limit, or the grace's
  // end when never heard; 0 when fresh.
  [[nodiscard]] std::int64_t staleOnset(std::int64_t now_ns, std::int64_t last_ns,
                                        std::int64_t limit_ns) const;

  FaultLimits limits_;
  std::int64_t start_ns_ = 0;
  std::uint32_t active_ = 0;
  std::array<std::int64_t, kKinds> onset_ns_{};
  std::array<const char*, kKinds> reason_{};
};

}  // namespace divsnav::daemon
