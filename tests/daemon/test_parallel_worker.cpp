// The estimation stage's second thread (ParallelWorker): both pieces done when runBoth()
// returns, piece b on the other thread while it runs, both on the caller's when it does not.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "parallel_worker.h"

namespace divsnav::daemon {
namespace {

struct Piece {
  std::thread::id ran_on;
  int runs = 0;
  static void run(void* context) {
    auto& p = *static_cast<Piece*>(context);
    p.ran_on = std::this_thread::get_id();
    ++p.runs;
  }
};

TEST(ParallelWorker, WithoutItsThreadBothPiecesRunOnTheCaller) {
  ParallelWorker worker;
  Piece a;
  Piece b;
  worker.runBoth(&Piece::run, &a, &Piece::run, &b);
  EXPECT_EQ(a.runs, 1);
  EXPECT_EQ(b.runs, 1);
  EXPECT_EQ(a.ran_on, std::this_thread::get_id());
  EXPECT_EQ(b.ran_on, std::this_thread::get_id());
  EXPECT_EQ(worker.piecesRun(), 0U);
}

/// The worker with its second thread running: until run() has started, runBoth() may still run
/// b itself, so start() waits for a first piece handed over. stop() ends the thread.
struct RunningWorker {
  ParallelWorker worker;
  std::atomic<bool> stop_flag{false};
  std::thread second;
  void start() {
    second = std::thread([this] { worker.run(stop_flag); });
    while (worker.piecesRun() == 0) {
      Piece a;
      Piece b;
      worker.runBoth(&Piece::run, &a, &Piece::run, &b);
      ASSERT_EQ(b.runs, 1);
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

TEST(ParallelWorker, PieceBRunsOnItsThreadAndIsDoneWhenRunBothReturns) {
  RunningWorker running;
  ASSERT_NO_FATAL_FAILURE(running.start());
  ParallelWorker& worker = running.worker;
  const std::thread::id second = running.second.get_id();
  constexpr int kCalls = 20'000;
  int elsewhere = 0;
  for (int i = 0; i < kCalls; ++i) {
    Piece a;
    Piece b;
    worker.runBoth(&Piece::run, &a, &Piece::run, &b);
    ASSERT_EQ(a.runs, 1);
    ASSERT_EQ(b.runs, 1) << "runBoth() returned before piece b was done (call " << i << ")";
    EXPECT_EQ(a.ran_on, std::this_thread::get_id());
    elsewhere += b.ran_on == second ? 1 : 0;
  }
  EXPECT_EQ(elsewhere, kCalls);
  running.stop();
  // Stopped: the caller runs both again.
  Piece a;
  Piece b;
  worker.runBoth(&Piece::run, &a, &Piece::run, &b);
  EXPECT_EQ(b.ran_on, std::this_thread::get_id());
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

}  // namespace
}  // namespace divsnav::daemon
