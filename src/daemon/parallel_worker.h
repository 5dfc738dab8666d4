#pragma once

#include <atomic>
#include <cstdint>

#include "divsnav/nav/parallel_runner.h"
#include "doorbell.h"

namespace divsnav::daemon {

/// \brief The estimation stage's second thread: runBoth() (on the estimation thread) hands
/// piece b to the thread in run() and does piece a itself, then waits for b.
///
/// The handoff is one atomic slot and two futex doorbells: no allocation, lock or log (real-time
/// safe on both threads). The wait for b spins briefly (b usually ends first: the floor's piece
/// is the smaller), then sleeps on the doorbell. When run() is not running (not started, or
/// stopped), runBoth() runs both pieces itself.
///
/// One caller of runBoth() at a time; run() on one other thread; stop it (its stop flag, then
/// wake()) only once no runBoth() is under way (after the estimation thread has ended).
class ParallelWorker final : public nav::ParallelRunner {
 public:
  void runBoth(Task a, void* a_context, Task b, void* b_context) override;

  /// \brief The second thread's loop: runs each piece handed over until \a stop (then wake()).
  void run(const std::atomic<bool>& stop);
  /// \brief Wakes run() to see its stop flag.
  void wake() { request_bell_.ring(); }

  /// \brief Pieces the second thread ran (for tests).
  [[nodiscard]] std::uint64_t piecesRun() const {
    return pieces_run_.load(std::memory_order_relaxed);
  }

 private:
  std::atomic<bool> running_{false};
  std::atomic<Task> task_{nullptr};  // the piece handed over; nullptr once done
  void* context_ = nullptr;          // written before task_ (release), read after it (acquire)
  Doorbell request_bell_;
  Doorbell done_bell_;
  std::atomic<std::uint64_t> pieces_run_{0};
};

}  // namespace divsnav::daemon
