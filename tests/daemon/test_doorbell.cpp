// The daemon's doorbell (Doorbell): a ring makes a waiting thread return, a ring before a wait
// makes that wait return at once, no ring is ever lost, and a ring with nobody waiting makes
// no futex call.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "doorbell.h"

namespace divsnav::daemon {
namespace {

TEST(Doorbell, ARingWithNobodyWaitingMakesNoFutexCallAndEndsTheNextWaitAtOnce) {
  Doorbell bell;
  const std::uint32_t seen = bell.seen();
  bell.ring();
  EXPECT_EQ(bell.wakeCalls(), 0U);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(bell.waitFor(seen, 5'000'000'000));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
  // AND a wait with the new count times out
  EXPECT_FALSE(bell.waitFor(bell.seen(), 1'000'000));
}

TEST(Doorbell, ARingWakesASleepingWaiter) {
  Doorbell bell;
  std::atomic<bool> woken{false};
  std::atomic<bool> waiting{false};
  std::thread waiter([&] {
    const std::uint32_t seen = bell.seen();
    waiting.store(true);
    woken.store(bell.waitFor(seen, 10'000'000'000));
  });
  while (!waiting.load()) {
    std::this_thread::yield();
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // asleep in the futex by now
  bell.ring();
  waiter.join();
  EXPECT_TRUE(woken.load());
  EXPECT_EQ(bell.wakeCalls(), 1U);
}

TEST(Doorbell, NoRingIsLostBetweenTwoThreadsHandingATokenBackAndForth) {
  // Two threads pass a token 20 000 times, each sleeping on its doorbell until it has it: a
  // lost wake-up would leave one asleep until its 5 s deadline (the wait returns false).
  Doorbell to_a;
  Doorbell to_b;
  std::atomic<int> token{0};  // even: a's turn, odd: b's
  constexpr int kRounds = 20'000;
  std::atomic<int> timeouts{0};
  const auto player = [&](Doorbell& mine, Doorbell& theirs, int parity) {
    for (int round = parity; round < 2 * kRounds; round += 2) {
      for (;;) {
        const std::uint32_t seen = mine.seen();
        if (token.load() == round) {
          break;
        }
        if (!mine.waitFor(seen, 5'000'000'000)) {
          timeouts.fetch_add(1);
        }
      }
      token.store(round + 1);
      theirs.ring();
    }
  };
  std::thread b([&] { player(to_b, to_a, 1); });
  player(to_a, to_b, 0);
  b.join();
  EXPECT_EQ(token.load(), 2 * kRounds);
  EXPECT_EQ(timeouts.load(), 0);
  // AND some rings found the other thread asleep (the futex path ran), some not
  EXPECT_GT(to_a.wakeCalls() + to_b.wakeCalls(), 0U);
}

}  // namespace
}  // namespace divsnav::daemon
