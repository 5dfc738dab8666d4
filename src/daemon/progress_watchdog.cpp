#include "progress_watchdog.h"

namespace divsnav::daemon {

void ProgressWatchdog::watch(const char* name, const std::atomic<std::uint64_t>& counter) {
  loops_.push_back(Loop{name, &counter, counter.load(std::memory_order_relaxed)});
}

void ProgressWatchdog::start(std::int64_t min_interval_ns, std::int64_t now_ns) {
  min_interval_ns_ = min_interval_ns;
  last_ping_ns_ = now_ns;
  for (Loop& loop : loops_) {
    loop.at_last_ping = loop.counter->load(std::memory_order_relaxed);
  }
  armed_ = true;
}

bool ProgressWatchdog::poll(std::int64_t now_ns) {
  if (!armed_ || now_ns - last_ping_ns_ < min_interval_ns_) {
    return false;
  }
  for (const Loop& loop : loops_) {
    if (loop.counter->load(std::memory_order_relaxed) == loop.at_last_ping) {
      return false;
    }
  }
  for (Loop& loop : loops_) {
    loop.at_last_ping = loop.counter->load(std::memory_order_relaxed);
  }
  last_ping_ns_ = now_ns;
  return true;
}

std::string ProgressWatchdog::stalledLoops() const {
  std::string out;
  for (const Loop& loop : loops_) {
    if (loop.counter->load(std::memory_order_relaxed) == loop.at_last_ping) {
      out += out.empty() ? "" : ", ";
      out += loop.name;
    }
  }
  return out;
}

}  // namespace divsnav::daemon
