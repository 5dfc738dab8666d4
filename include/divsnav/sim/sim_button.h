#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "divsnav/hardware/button.h"
#include "divsnav/hardware/clock.h"
#include "divsnav/hardware/debouncer.h"

namespace divsnav::sim {

/// \brief The teach button of the simulated robot: hw::Button driven by press() instead of a
/// GPIO line, through the same hw::Debouncer as hw::GpioButton, so a press gives the same
/// ButtonEvent (kShort/kLong by DebounceConfig::long_press_ns, timestamp at the press edge,
/// duration between the edges) as the real button, on the \a clock's time.
///
/// press(duration_ns) schedules a press edge at the clock's now and a release edge
/// duration_ns later (optionally with contact bounce); read() hands the scheduled edges that
/// are due to the debouncer and returns a completed press. read() never blocks: with nothing
/// to report it returns kTimeout at once whatever \a timeout_ms (in lockstep, time only
/// moves when the simulation moves it).
///
/// Lifecycle as hw::Lifecycle (configure → activate → … → deactivate → cleanup); press() is
/// accepted in any state, read() only while active. Real-time safe (no allocation after
/// construction); not thread-safe. Borrows the clock, which must outlive the button.
class SimButton final : public hw::Button {
 public:
  static constexpr std::size_t kMaxEdges = 32;

  explicit SimButton(const hw::Clock& clock, hw::DebounceConfig config = {});

  [[nodiscard]] hw::Status configure() override;
  [[nodiscard]] hw::Status activate() override;
  /// \brief The next completed press, if one is due at the clock's now (never blocks).
  [[nodiscard]] hw::Status read(hw::ButtonEvent& event, int timeout_ms) override;
  [[nodiscard]] hw::Status deactivate() override;
  void cleanup() override;
  [[nodiscard]] const std::string& lastError() const override { return error_; }

  /// \brief Presses the button now for \a duration_ns (> 0), with \a bounces extra contact
  /// bounces of 1 ms on each edge (0: clean edges).
  /// \return false when the edge schedule is full or the press would start before the end
  ///         of the previous one.
  bool press(std::int64_t duration_ns, int bounces = 0);

 private:
  struct Edge {
    bool pressed = false;
    std::int64_t timestamp_ns = 0;
  };
  bool schedule(bool pressed, std::int64_t timestamp_ns);
  [[nodiscard]] hw::Status fail(const char* what);

  const hw::Clock& clock_;
  hw::DebounceConfig config_;
  hw::Debouncer debouncer_;
  hw::Lifecycle lifecycle_ = hw::Lifecycle::kUnconfigured;
  std::array<Edge, kMaxEdges> edges_{};
  std::size_t edge_head_ = 0;
  std::size_t edge_count_ = 0;
  std::int64_t last_edge_ns_ = 0;
  std::string error_;
};

}  // namespace divsnav::sim
