#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "divsnav/hardware/button.h"
#include "divsnav/hardware/debouncer.h"

namespace divsnav::hw {

/// \brief Settings of the GPIO teach button (parsed by the caller; no I/O here).
struct GpioButtonConfig {
  std::string line_name = "teach_button";  ///< GPIO line name, searched on every chip
  /// When not empty: the line is offset \a line_offset on this chip (a name such as
  /// "gpiochip0" or a /dev/gpiochipN path) and line_name is not searched.
  std::string chip{};
  unsigned line_offset = 0;
  bool active_low = false;         ///< pressed reads 0 (button to ground with a pull-up)
  DebounceConfig debounce{};       ///< settle time and long-press duration
  std::string consumer = "divsd";  ///< shown by gpioinfo while the line is held
};

/// \brief The teach button on a GPIO line, through libgpiod 1.6's C++ bindings: both edges with
/// kernel timestamps (CLOCK_MONOTONIC), software debounce and short/long classification
/// (Debouncer).
///
/// State machine (Lifecycle, see status.h): configure() finds the line by name (kError when no
/// chip has it); activate() requests it for both-edge events and samples its level;
/// read() returns each completed press (at its release); deactivate() releases the line;
/// cleanup() forgets it. libgpiod's C++ exceptions never leave this class: they become kError,
/// or kDisconnected when the chip went away (ENODEV).
///
/// Real-time safety: read() does not allocate, lock or log in steady state (one poll and one
/// read(2) per edge); errors set lastError(), which allocates. One thread uses an object.
class GpioButton final : public Button {
 public:
  explicit GpioButton(GpioButtonConfig config);
  ~GpioButton() override;
  GpioButton(const GpioButton&) = delete;
  GpioButton& operator=(const GpioButton&) = delete;
  GpioButton(GpioButton&&) = delete;
  GpioButton& operator=(GpioButton&&) = delete;

  [[nodiscard]] Status configure() override;
  [[nodiscard]] Status activate() override;
  /// \brief Waits up to \a timeout_ms for the next debounced press (reported when released).
  [[nodiscard]] Status read(ButtonEvent& event, int timeout_ms) override;
  [[nodiscard]] Status deactivate() override;
  void cleanup() override;
  [[nodiscard]] const std::string& lastError() const override { return error_; }

  /// \brief The chip holding the line, e.g. "gpiochip0" (valid after configure()).
  [[nodiscard]] const std::string& chipName() const { return chip_name_; }
  /// \brief The line's offset on its chip (valid after configure()).
  [[nodiscard]] unsigned int lineOffset() const { return offset_; }
  /// \brief Raw edges seen since activate() (bounces included).
  [[nodiscard]] std::uint64_t rawEdges() const { return raw_edges_; }
  /// \brief Times the line's level disagreed with the edges read (a lost edge) and the
  /// debouncer was resynchronised (since activate()).
  [[nodiscard]] std::uint64_t resyncs() const { return resyncs_; }
  [[nodiscard]] Lifecycle lifecycle() const { return lifecycle_; }

 private:
  struct Line;  ///< holds the gpiod::line, keeps <gpiod.hpp> out of this header

  Status fail(Status status, const std::string& what);
  /// Waits up to \a timeout_ms for an edge on the line: 1 when one is pending (or the line
  /// hung up: event_read() then reports ENODEV), 0 on timeout, -errno on failure.
  [[nodiscard]] int edgePending(int timeout_ms);

  GpioButtonConfig config_;
  Lifecycle lifecycle_ = Lifecycle::kUnconfigured;
  std::unique_ptr<Line> line_;
  Debouncer debouncer_;
  std::string chip_name_;
  unsigned int offset_ = 0;
  std::uint64_t raw_edges_ = 0;
  std::uint64_t resyncs_ = 0;
  std::string error_;
};

}  // namespace divsnav::hw
