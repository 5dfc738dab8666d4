#include "divsnav/hardware/debouncer.h"

namespace divsnav::hw {

void Debouncer::reset(bool pressed, std::int64_t now_ns) {
  stable_pressed_ = raw_pressed_ = pressed;
  active_ = false;
  burst_start_ns_ = last_edge_ns_ = now_ns;
  press_ns_ = now_ns;
  press_known_ = false;
}

std::optional<ButtonEvent> Debouncer::edge(bool pressed, std::int64_t timestamp_ns) {
  // A level that was already stable before this edge settles first.
  std::optional<ButtonEvent> event = poll(timestamp_ns);
  if (pressed == raw_pressed_) {
    return event;  // a repeated level (a missed edge): no change
  }
  raw_pressed_ = pressed;
  if (!active_) {
    active_ = true;
    burst_start_ns_ = timestamp_ns;
  }
  last_edge_ns_ = timestamp_ns;
  return event;
}

std::optional<ButtonEvent> Debouncer::poll(std::int64_t now_ns) {
  if (!active_ || now_ns - last_edge_ns_ < config_.settle_ns) {
    return std::nullopt;
  }
  return settle();
}

std::optional<std::int64_t> Debouncer::nextDeadline() const {
  if (!active_) {
    return std::nullopt;
  }
  return last_edge_ns_ + config_.settle_ns;
}

std::optional<ButtonEvent> Debouncer::settle() {
  active_ = false;
  if (raw_pressed_ == stable_pressed_) {
    return std::nullopt;  // a glitch that bounced back
  }
  stable_pressed_ = raw_pressed_;
  if (stable_pressed_) {
    press_ns_ = burst_start_ns_;
    press_known_ = true;
    return std::nullopt;
  }
  if (!press_known_) {
    return std::nullopt;  // held since before reset()
  }
  press_known_ = false;
  ButtonEvent event;
  event.timestamp_ns = press_ns_;
  event.duration_ns = burst_start_ns_ - press_ns_;
  event.press =
      event.duration_ns >= config_.long_press_ns ? ButtonPress::kLong : ButtonPress::kShort;
  return event;
}

}  // namespace divsnav::hw
