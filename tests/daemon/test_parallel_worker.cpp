// The estimation stage's second thread (ParallelWorker): both pieces done when runBoth()
// returns, piece b on the other thread while piece a runs, on the caller's when that thread
// has not taken it by the time a ends, and both on the caller's when the thread is not running;
// an anticipated piece is handed over without a futex wake, and anticipation stops with the
// pieces.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "parallel_worker.h"

namespace divsnav::daemon {
namespace {

struct Piece {
  std::thread::id ran_on;    // written before runs
  std::atomic<int> runs{0};  // another thread's piece a may wait for it
  static void run(void* context) {
    auto& p = *static_cast<Piece*>(context);
    p.ran_on = std::this_thread::get_id();
    p.runs.fetch_add(1);
  }
};

TEST(ParallelWorker, WithoutItsThreadBothPiecesRunOnTheCaller) {
  ParallelWorker worker;
  Piece a;
  Piece b;
  worker.runBoth(&Piece::run, &a, &Piece::run, &b);
  EXPECT_EQ(a.runs.load(), 1);
  EXPECT_EQ(b.runs.load(), 1);
  EXPECT_EQ(a.ran_on, std::this_thread::get_id());
  EXPECT_EQ(b.ran_on, std::this_thread::get_id());
  EXPECT_EQ(worker.piecesRun(), 0U);
}

/// Piece a that waits (up to a deadline) for piece b to have run: while it waits, only the
/// second thread can run b.
struct WaitForB {
  const Piece* b = nullptr;
  std::chrono::steady_clock::duration patience{};
  static void run(void* context) {
    const auto& w = *static_cast<WaitForB*>(context);
    const auto deadline = std::chrono::steady_clock::now() + w.patience;
    while (w.b->runs.load() == 0 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::yield();
    }
  }
};

/// The worker with its second thread running: until run() has started, runBoth() runs b
/// itself, so start() hands pieces over until the second thread has run one. stop() ends it.
struct RunningWorker {
  ParallelWorker worker;
  std::atomic<bool> stop_flag{false};
  std::thread second;
  void start() {
    second = std::thread([this] { worker.run(stop_flag); });
    while (worker.piecesRun() == 0) {
      Piece b;
      WaitForB a{&b, std::chrono::milliseconds(1)};
      worker.runBoth(&WaitForB::run, &a, &Piece::run, &b);
      ASSERT_EQ(b.runs.load(), 1);
    }
  }
  void stop() {
    stop_flag.store(true);
    worker.wake();
    if (second.joinable()) {
      second.join();
    }
  }
  ~RunningWorker() { stop(); }
};

TEST(ParallelWorker, PieceBRunsOnItsThreadWhilePieceARuns) {
  RunningWorker running;
  ASSERT_NO_FATAL_FAILURE(running.start());
  ParallelWorker& worker = running.worker;
  const std::thread::id second = running.second.get_id();
  // (start() may have taken pieces back while the second thread was starting.)
  const std::uint64_t taken_back_before = worker.piecesTakenBack();
  constexpr int kCalls = 20'000;
  for (int i = 0; i < kCalls; ++i) {
    Piece b;
    WaitForB a{&b, std::chrono::seconds(10)};
    worker.runBoth(&WaitForB::run, &a, &Piece::run, &b);
    ASSERT_EQ(b.runs.load(), 1) << "runBoth() returned before piece b was done (call " << i << ")";
    ASSERT_EQ(b.ran_on, second) << "call " << i;
  }
  EXPECT_EQ(worker.piecesTakenBack(), taken_back_before);
  running.stop();
  // Stopped: the caller runs both again.
  Piece a;
  Piece b;
  worker.runBoth(&Piece::run, &a, &Piece::run, &b);
  EXPECT_EQ(b.ran_on, std::this_thread::get_id());
}

TEST(ParallelWorker, PieceBNotTakenWhenPieceAEndsRunsOnTheCaller) {
  // A piece a that ends at once: the second thread, asleep on its doorbell, has (almost) never
  // taken b by then, and the caller runs b itself instead of waiting for it to wake. Either
  // way every b runs once, and is done when runBoth() returns.
  RunningWorker running;
  ASSERT_NO_FATAL_FAILURE(running.start());
  ParallelWorker& worker = running.worker;
  // Counted from here: start() may have taken pieces back while the second thread was starting.
  const std::uint64_t run_before = worker.piecesRun();
  const std::uint64_t taken_back_before = worker.piecesTakenBack();
  constexpr int kCalls = 2'000;
  int on_caller = 0;
  for (int i = 0; i < kCalls; ++i) {
    Piece a;
    Piece b;
    worker.runBoth(&Piece::run, &a, &Piece::run, &b);
    ASSERT_EQ(a.runs.load(), 1);
    ASSERT_EQ(b.runs.load(), 1) << "runBoth() returned before piece b was done (call " << i << ")";
    EXPECT_EQ(a.ran_on, std::this_thread::get_id());
    on_caller += b.ran_on == std::this_thread::get_id() ? 1 : 0;
  }
  EXPECT_GT(on_caller, 0);
  EXPECT_EQ(worker.piecesTakenBack() - taken_back_before, static_cast<std::uint64_t>(on_caller));
  EXPECT_EQ(worker.piecesRun() - run_before, static_cast<std::uint64_t>(kCalls - on_caller));
}

TEST(ParallelWorker, TheTwoPiecesOverlapInTime) {
  // Each piece waits for the other to have started: only two threads at once get through.
  RunningWorker running;
  ASSERT_NO_FATAL_FAILURE(running.start());
  struct Meeting {
    std::atomic<int> arrived{0};
    static void run(void* context) {
      auto& m = *static_cast<Meeting*>(context);
      m.arrived.fetch_add(1);
      while (m.arrived.load() < 2) {
        std::this_thread::yield();
      }
    }
  } meeting;
  running.worker.runBoth(&Meeting::run, &meeting, &Meeting::run, &meeting);
  EXPECT_EQ(meeting.arrived.load(), 2);
}

// runBoth() with a piece a that waits for b: b always runs on the second thread. \return the
// futex wakes runBoth() made to hand b over.
std::uint64_t handOverWaking(ParallelWorker& worker) {
  const std::uint64_t before = worker.requestWakeCalls();
  Piece b;
  WaitForB a{&b, std::chrono::seconds(10)};
  worker.runBoth(&WaitForB::run, &a, &Piece::run, &b);
  EXPECT_EQ(b.runs.load(), 1);
  return worker.requestWakeCalls() - before;
}

TEST(ParallelWorker, AnAnticipatedPieceIsHandedOverWithoutAFutexWake) {
  RunningWorker running;
  ASSERT_NO_FATAL_FAILURE(running.start());
  ParallelWorker& worker = running.worker;
  constexpr int kCalls = 100;
  // GIVEN a second thread asleep (each piece handed over well after its poll has ended)
  int woken_asleep = 0;
  for (int i = 0; i < kCalls; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    woken_asleep += handOverWaking(worker) > 0 ? 1 : 0;
  }
  // WHEN each piece is anticipated, and handed over once the thread polls for it
  int woken_anticipated = 0;
  int polled = 0;
  for (int i = 0; i < kCalls; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    worker.anticipate();
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (!worker.polling() && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::yield();
    }
    polled += worker.polling() ? 1 : 0;
    woken_anticipated += handOverWaking(worker) > 0 ? 1 : 0;
  }
  // THEN asleep, (nearly) every hand-over wakes it with the futex (a loaded machine may have
  // left it unscheduled); polling, (nearly) none does (it may have stopped polling just then)
  EXPECT_GE(woken_asleep, kCalls * 9 / 10);
  EXPECT_GE(polled, kCalls * 9 / 10);
  EXPECT_LE(woken_anticipated, kCalls / 10);
  EXPECT_EQ(worker.anticipations(), static_cast<std::uint64_t>(kCalls));
}

TEST(ParallelWorker, AnticipationStopsTwoCallsAfterTheLastPiece) {
  RunningWorker running;
  ASSERT_NO_FATAL_FAILURE(running.start());
  ParallelWorker& worker = running.worker;
  // GIVEN pieces handed over, each anticipated
  for (int i = 0; i < 10; ++i) {
    worker.anticipate();
    (void)handOverWaking(worker);
  }
  const std::uint64_t before = worker.anticipations();
  EXPECT_GE(before, 9U);
  // WHEN frames keep coming but no piece is handed over (not replaying, or no frame selected)
  for (int i = 0; i < 6; ++i) {
    worker.anticipate();
  }
  // THEN the thread is woken for the next two frames only, then left asleep
  EXPECT_EQ(worker.anticipations() - before, 2U);
  // AND a piece handed over again brings anticipation back
  (void)handOverWaking(worker);
  worker.anticipate();
  EXPECT_EQ(worker.anticipations() - before, 3U);
}

TEST(ParallelWorker, WithoutItsThreadNothingIsAnticipated) {
  ParallelWorker worker;
  Piece a;
  Piece b;
  worker.runBoth(&Piece::run, &a, &Piece::run, &b);
  worker.anticipate();
  EXPECT_EQ(worker.anticipations(), 0U);
}

}  // namespace
}  // namespace divsnav::daemon
