#pragma once

#include <cstdint>
#include <string>

#include "divsnav/hardware/status.h"

namespace divsnav::hw {

/// \brief A debounced press of the teach button.
enum class ButtonPress {
  kShort,  ///< released before the long-press duration
  kLong,   ///< held for at least the long-press duration
};

struct ButtonEvent {
  ButtonPress press = ButtonPress::kShort;
  std::int64_t timestamp_ns = 0;  ///< time of the press (debounced edge), CLOCK_MONOTONIC
  std::int64_t duration_ns = 0;   ///< how long it was held
};

/// \brief The teach button: a GPIO line on the robot, a scripted one in the simulator.
/// Lifecycle as Lifecycle; read() is real-time safe.
class Button {
 public:
  Button() = default;
  virtual ~Button() = default;
  Button(const Button&) = delete;
  Button& operator=(const Button&) = delete;
  Button(Button&&) = delete;
  Button& operator=(Button&&) = delete;
  [[nodiscard]] virtual Status configure() = 0;
  [[nodiscard]] virtual Status activate() = 0;
  /// \brief Waits up to \a timeout_ms for the next debounced press.
  [[nodiscard]] virtual Status read(ButtonEvent& event, int timeout_ms) = 0;
  [[nodiscard]] virtual Status deactivate() = 0;
  virtual void cleanup() = 0;
  [[nodiscard]] virtual const std::string& lastError() const = 0;
};

}  // namespace divsnav::hw
