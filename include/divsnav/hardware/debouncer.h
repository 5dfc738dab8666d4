#pragma once

#include <cstdint>
#include <optional>

#include "divsnav/hardware/button.h"

namespace divsnav::hw {

/// \brief Timing of the teach button's debounce and press classification.
struct DebounceConfig {
  /// A level must stay unchanged this long before it counts, nanoseconds.
  std::int64_t settle_ns = 20'000'000;
  /// Presses held at least this long are kLong, shorter ones kShort, nanoseconds.
  std::int64_t long_press_ns = 1'000'000'000;
};

/// \brief Turns raw, bouncing edges of a push button into debounced presses (pure logic: no
/// I/O, no clock of its own, no allocation; real-time safe; one thread).
///
/// The raw level is reported with edge() at each edge's timestamp. A level becomes the
/// debounced level once it has stayed unchanged for settle_ns; the caller asks with
/// poll(now) (and may sleep until nextDeadline()). A debounced press → release pair gives one
/// ButtonEvent: timestamp_ns is the first raw edge of the press that settled, duration_ns the
/// time between the debounced press and the debounced release edges' first raw edges.
/// State: released (debounced) ⇄ pressed (debounced); a raw level that bounces back within
/// settle_ns changes nothing.
class Debouncer {
 public:
  explicit Debouncer(DebounceConfig config = {}) : config_(config) {}

  /// \brief Starts over with the button \a pressed (true) or released at \a now_ns. A press
  /// already under way at reset gives no event when it ends (its start is unknown).
  void reset(bool pressed, std::int64_t now_ns);
  /// \brief A raw edge: the line now reads \a pressed, at \a timestamp_ns (monotonic, ns).
  /// Returns a press completed by the settling of an earlier level, if any.
  [[nodiscard]] std::optional<ButtonEvent> edge(bool pressed, std::int64_t timestamp_ns);
  /// \brief Time has reached \a now_ns: settles the pending level if it has been stable long
  /// enough. \return the press it completed, if any.
  [[nodiscard]] std::optional<ButtonEvent> poll(std::int64_t now_ns);
  /// \brief When the pending level settles (ns), or nothing when no edge is pending.
  [[nodiscard]] std::optional<std::int64_t> nextDeadline() const;
  /// \brief The debounced level.
  [[nodiscard]] bool pressed() const { return stable_pressed_; }
  /// \brief The latest raw level reported by edge() (or reset()).
  [[nodiscard]] bool rawPressed() const { return raw_pressed_; }

 private:
  [[nodiscard]] std::optional<ButtonEvent> settle();

  DebounceConfig config_;
  bool stable_pressed_ = false;      ///< debounced level
  bool raw_pressed_ = false;         ///< latest raw level
  bool active_ = false;              ///< edges seen since the level last settled
  std::int64_t burst_start_ns_ = 0;  ///< first raw edge since the level last settled
  std::int64_t last_edge_ns_ = 0;    ///< latest raw edge
  std::int64_t press_ns_ = 0;        ///< start of the debounced press
  bool press_known_ = false;         ///< the current press began after reset()
};

}  // namespace divsnav::hw
