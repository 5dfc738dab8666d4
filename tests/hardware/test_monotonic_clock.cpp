// MonotonicClock: now is CLOCK_MONOTONIC, sleepUntil() never returns before its deadline, not
// even when signals interrupt the sleep. No timing assertion beyond "not before".
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "divsnav/common/clock.h"
#include "divsnav/hardware/clock.h"

namespace {

using divsnav::hw::MonotonicClock;

TEST(MonotonicClock, NowIsTheMonotonicClock) {
  const MonotonicClock clock;
  const std::int64_t a = divsnav::common::monotonicNowNs();
  const std::int64_t b = clock.nowNs();
  const std::int64_t c = divsnav::common::monotonicNowNs();
  EXPECT_LE(a, b);
  EXPECT_LE(b, c);
}

TEST(MonotonicClock, SleepUntilDoesNotReturnBeforeTheDeadline) {
  MonotonicClock clock;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t deadline = clock.nowNs() + 1'000'000 + i * 100'000;
    clock.sleepUntil(deadline);
    EXPECT_GE(clock.nowNs(), deadline) << i;
  }
}

TEST(MonotonicClock, ADeadlineInThePastReturns) {
  MonotonicClock clock;
  clock.sleepUntil(clock.nowNs() - 1'000'000);
  clock.sleepUntil(0);
  SUCCEED();
}

void onSignal(int) {}

TEST(MonotonicClock, SignalsDuringTheSleepDoNotEndItEarly) {
  // GIVEN a signal handler without SA_RESTART (clock_nanosleep then returns EINTR)
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  struct sigaction old {};
  ASSERT_EQ(sigaction(SIGUSR1, &sa, &old), 0);
  // WHEN another thread signals the sleeper again and again during a 200 ms sleep
  MonotonicClock clock;
  const pthread_t sleeper = pthread_self();
  std::atomic<bool> done{false};
  std::atomic<int> sent{0};
  std::thread signaller([&] {
    while (!done.load()) {
      pthread_kill(sleeper, SIGUSR1);
      ++sent;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  const std::int64_t deadline = clock.nowNs() + 200'000'000;
  clock.sleepUntil(deadline);
  const std::int64_t woke = clock.nowNs();
  done.store(true);
  signaller.join();
  sigaction(SIGUSR1, &old, nullptr);
  // THEN it still slept until the deadline
  EXPECT_GE(woke, deadline);
  EXPECT_GT(sent.load(), 1);
}

}  // namespace
