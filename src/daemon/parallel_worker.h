#pragma once

#include <atomic>
#include <cstdint>

#include "divsnav/nav/parallel_runner.h"
#include "doorbell.h"

namespace divsnav::daemon {

/// \brief The estimation stage's second thread: runBoth() (on the estimation thread) hands
/// piece b to the thread in run() and does piece a itself, then waits for b.
///
/// The handoff is one atomic state and two futex doorbells: no allocation, lock or log
/// (real-time safe on both threads). When a is done and the second thread has not taken b yet
/// (it is still waking up, or its core is busy), runBoth() takes b back and runs it itself: a
/// frame never waits for that thread to be scheduled, so the step takes at most about the time
/// of both pieces on one thread. Once b is taken, the wait for it spins briefly (b usually ends
/// first: the floor's piece is the smaller), then sleeps on the doorbell. When run() is not
/// running (not started, or stopped), runBoth() runs both pieces itself.
///
/// A sleeping second thread costs the frame its wake-up (the futex wake in runBoth(), several
/// µs in a virtual machine, and the thread's own wake-up latency). anticipate(), called by the
/// thread that hands the frame to the estimation thread (divsd's capture thread, right after
/// it), wakes the second thread in time instead: it then polls for the piece for up to
/// kAnticipation_ns (yielding its CPU now and then to any thread of the same priority that
/// wants it), so the piece is taken at once and runBoth() rings no futex. It does so
/// only while pieces are being handed over (one in the last two anticipate() calls): a daemon
/// that is not replaying, or a replay that selects no frames, keeps it asleep.
///
/// One caller of runBoth() at a time, one of anticipate(); run() on one other thread; stop it
/// (its stop flag, then wake()) only once no runBoth() is under way (after the estimation
/// thread has ended).
class ParallelWorker final : public nav::ParallelRunner {
 public:
  void runBoth(Task a, void* a_context, Task b, void* b_context) override;

  /// \brief The second thread's loop: runs each piece handed over until \a stop (then wake()).
  void run(const std::atomic<bool>& stop);
  /// \brief Wakes run() to see its stop flag.
  void wake() { request_bell_.ring(); }
  /// \brief A runBoth() is likely soon (a frame is on its way to the estimation thread): wakes
  /// run() to poll for its piece, while pieces are being handed over (see the class).
  void anticipate();
  /// \brief How long run() polls for a piece after anticipate(), ns.
  static constexpr std::int64_t kAnticipation_ns = 1'000'000;

  /// \brief Futex wakes made on the second thread's doorbell, by runBoth() or anticipate()
  /// (for tests).
  [[nodiscard]] std::uint64_t requestWakeCalls() const { return request_bell_.wakeCalls(); }
  /// \brief True while run() polls for an anticipated piece (for tests).
  [[nodiscard]] bool polling() const { return polling_.load(std::memory_order_acquire); }
  /// \brief anticipate() calls that woke the second thread to poll (for tests).
  [[nodiscard]] std::uint64_t anticipations() const {
    return anticipations_.load(std::memory_order_relaxed);
  }

  /// \brief Pieces the second thread ran (for tests).
  [[nodiscard]] std::uint64_t piecesRun() const {
    return pieces_run_.load(std::memory_order_relaxed);
  }
  /// \brief Pieces b that runBoth() took back and ran itself, the second thread not having
  /// taken them by the time piece a was done (for tests).
  [[nodiscard]] std::uint64_t piecesTakenBack() const {
    return pieces_taken_back_.load(std::memory_order_relaxed);
  }

 private:
  // The handoff of piece b: kIdle → kOffered (runBoth()) → kTaken (run()) → kDone (run())
  // → kIdle (runBoth()); or kOffered → kIdle when runBoth() takes it back.
  static constexpr int kIdle = 0;
  static constexpr int kOffered = 1;
  static constexpr int kTaken = 2;
  static constexpr int kDone = 3;
  std::atomic<bool> running_{false};
  std::atomic<int> state_{kIdle};
  // Piece b: written before state_ becomes kOffered (release), read after run() took it
  // (acquire).
  Task task_ = nullptr;
  void* context_ = nullptr;
  Doorbell request_bell_;
  Doorbell done_bell_;
  std::atomic<std::uint64_t> pieces_run_{0};
  std::atomic<std::uint64_t> pieces_taken_back_{0};
  // Anticipation: the pieces handed over (run or taken back) at the last two anticipate()
  // calls (anticipate()'s thread only), and the request to poll (anticipate() → run()).
  std::uint64_t handed_one_call_ago_ = 0;
  std::uint64_t handed_two_calls_ago_ = 0;
  std::atomic<bool> anticipating_{false};
  std::atomic<std::uint64_t> anticipations_{0};
  std::atomic<bool> polling_{false};
};

}  // namespace divsnav::daemon
