#include "divsnav/sim/live_clock.h"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>

#include "divsnav/common/clock.h"

namespace divsnav::sim {

namespace {

void sleepUntilWall(std::int64_t wall_ns) {
  const timespec deadline{static_cast<time_t>(wall_ns / 1'000'000'000),
                          static_cast<long>(wall_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

}  // namespace

LiveClock::LiveClock(double speed) : speed_(speed), wall0_ns_(common::monotonicNowNs()) {}

std::int64_t LiveClock::scaledNs(std::int64_t wall_ns) const {
  const std::int64_t wall0 = wall0_ns_.load(std::memory_order_acquire);
  return kStartNs +
         static_cast<std::int64_t>(std::floor(static_cast<double>(wall_ns - wall0) * speed_));
}

std::int64_t LiveClock::nowNs() const {
  // wall0 before the wall time (scaledNs reads it first): a hold-back between the two reads
  // can only make this reading smaller, and the fetch-max below keeps it monotonic anyway.
  const std::int64_t world = world_ns_.load(std::memory_order_acquire);
  const std::int64_t lead = lead_ns_.load(std::memory_order_relaxed);
  const std::int64_t wall0 = wall0_ns_.load(std::memory_order_acquire);
  const std::int64_t wall = common::monotonicNowNs();
  std::int64_t now =
      kStartNs + static_cast<std::int64_t>(std::floor(static_cast<double>(wall - wall0) * speed_));
  now = std::min(now, world + lead);
  std::int64_t last = last_ns_.load(std::memory_order_relaxed);
  while (now > last && !last_ns_.compare_exchange_weak(last, now, std::memory_order_relaxed)) {
  }
  return std::max(now, last);
}

std::int64_t LiveClock::wallDeadlineNs(std::int64_t sim_ns) const {
  const std::int64_t wall0 = wall0_ns_.load(std::memory_order_acquire);
  const double wall = std::ceil(static_cast<double>(sim_ns - kStartNs) / speed_);
  // One ns late rather than early: floor() in the forward mapping then reaches sim_ns.
  return wall0 + static_cast<std::int64_t>(wall) + 1;
}

void LiveClock::sleepUntil(std::int64_t deadline_ns) {
  while (nowNs() < deadline_ns) {
    sleepUntilWall(wakeDeadlineNs(deadline_ns));  // soon again while the world holds it back
  }
}

void LiveClock::bindWorld(std::int64_t world_ns, std::int64_t lead_ns) {
  lead_ns_.store(lead_ns, std::memory_order_relaxed);
  world_ns_.store(world_ns, std::memory_order_release);
}

void LiveClock::holdBack(std::int64_t sim_ns) {
  const std::int64_t wall = common::monotonicNowNs();
  const std::int64_t scaled = scaledNs(wall);
  if (scaled <= sim_ns) {
    return;
  }
  const std::int64_t wall0 =
      wall - static_cast<std::int64_t>(std::floor(static_cast<double>(sim_ns - kStartNs) / speed_));
  if (wall0 > wall0_ns_.load(std::memory_order_relaxed)) {
    wall0_ns_.store(wall0, std::memory_order_release);
    held_back_ns_.fetch_add(scaled - sim_ns, std::memory_order_relaxed);
  }
}

void LiveClock::unbindWorld() {
  holdBack(nowNs());
  world_ns_.store(kUnbound, std::memory_order_release);
}

}  // namespace divsnav::sim
