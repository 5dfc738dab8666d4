#include "divsnav/sim/sim_button.h"

namespace divsnav::sim {

namespace {
constexpr std::int64_t kBounceNs = 1'000'000;
}  // namespace

SimButton::SimButton(const hw::Clock& clock, hw::DebounceConfig config)
    : clock_(clock), config_(config), debouncer_(config) {
  error_.reserve(128);
}

hw::Status SimButton::fail(const char* what) {
  error_.assign("sim button: ");
  error_.append(what);
  return hw::Status::kError;
}

hw::Status SimButton::configure() {
  if (lifecycle_ != hw::Lifecycle::kUnconfigured) {
    return fail("configure while configured");
  }
  if (config_.settle_ns < 0 || config_.long_press_ns <= 0) {
    return fail("settle time must be >= 0 and long-press duration > 0");
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

hw::Status SimButton::activate() {
  if (lifecycle_ != hw::Lifecycle::kInactive) {
    return fail("activate before configure");
  }
  // As the GPIO backend: start from the line's level now; a press under way gives no event.
  debouncer_ = hw::Debouncer(config_);
  const std::int64_t now = clock_.nowNs();
  bool pressed = false;
  while (edge_count_ > 0 && edges_[edge_head_].timestamp_ns <= now) {
    pressed = edges_[edge_head_].pressed;
    edge_head_ = (edge_head_ + 1) % kMaxEdges;
    --edge_count_;
  }
  debouncer_.reset(pressed, now);
  lifecycle_ = hw::Lifecycle::kActive;
  return hw::Status::kOk;
}

hw::Status SimButton::deactivate() {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("deactivate while inactive");
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

void SimButton::cleanup() {
  edge_head_ = 0;
  edge_count_ = 0;
  lifecycle_ = hw::Lifecycle::kUnconfigured;
}

bool SimButton::schedule(bool pressed, std::int64_t timestamp_ns) {
  if (edge_count_ == kMaxEdges) {
    return false;
  }
  edges_[(edge_head_ + edge_count_) % kMaxEdges] = Edge{pressed, timestamp_ns};
  ++edge_count_;
  last_edge_ns_ = timestamp_ns;
  return true;
}

bool SimButton::press(std::int64_t duration_ns, int bounces) {
  const std::int64_t start = clock_.nowNs();
  const auto needed = static_cast<std::size_t>(2 + 4 * (bounces > 0 ? bounces : 0));
  if (duration_ns <= 0 || edge_count_ + needed > kMaxEdges ||
      (edge_count_ > 0 && start <= last_edge_ns_)) {
    return false;
  }
  // Each edge: the new level, then (bouncing) back and forth 1 ms apart, ending on it.
  auto edge = [&](bool level, std::int64_t t) {
    bool ok = schedule(level, t);
    for (int i = 0; i < bounces; ++i) {
      ok = ok && schedule(!level, t + (2 * i + 1) * kBounceNs / 2);
      ok = ok && schedule(level, t + (2 * i + 2) * kBounceNs / 2);
    }
    return ok;
  };
  return edge(true, start) && edge(false, start + duration_ns);
}

hw::Status SimButton::read(hw::ButtonEvent& event, int /*timeout_ms*/) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    return fail("read while not active");
  }
  const std::int64_t now = clock_.nowNs();
  while (edge_count_ > 0 && edges_[edge_head_].timestamp_ns <= now) {
    const Edge e = edges_[edge_head_];
    edge_head_ = (edge_head_ + 1) % kMaxEdges;
    --edge_count_;
    // As the GPIO backend: every edge in time order, then the settling at now.
    if (auto done = debouncer_.edge(e.pressed, e.timestamp_ns)) {
      event = *done;
      return hw::Status::kOk;
    }
  }
  if (auto done = debouncer_.poll(now)) {
    event = *done;
    return hw::Status::kOk;
  }
  return hw::Status::kTimeout;
}

}  // namespace divsnav::sim
