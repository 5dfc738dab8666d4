#include "parallel_worker.h"

#include <sched.h>

#include "divsnav/common/clock.h"

namespace divsnav::daemon {

namespace {
constexpr int kSpins = 2'000;  // about 20–50 µs of polling before the futex
constexpr std::int64_t kWaitSlice_ns = 10'000'000;
constexpr int kSpinsPerClockRead = 64;

void pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}
}  // namespace

void ParallelWorker::anticipate() {
  // Every piece handed over ends either run by the second thread or taken back.
  const std::uint64_t handed = pieces_run_.load(std::memory_order_relaxed) +
                               pieces_taken_back_.load(std::memory_order_relaxed);
  const bool handing_over = handed != handed_two_calls_ago_;
  handed_two_calls_ago_ = handed_one_call_ago_;
  handed_one_call_ago_ = handed;
  if (handing_over && running_.load(std::memory_order_acquire)) {
    anticipating_.store(true, std::memory_order_release);
    anticipations_.fetch_add(1, std::memory_order_relaxed);
    request_bell_.ring();
  }
}

void ParallelWorker::runBoth(Task a, void* a_context, Task b, void* b_context) {
  if (!running_.load(std::memory_order_acquire)) {
    a(a_context);
    b(b_context);
    return;
  }
  task_ = b;
  context_ = b_context;
  state_.store(kOffered, std::memory_order_release);
  request_bell_.ring();  // no futex call when the thread is polling (anticipate())
  a(a_context);
  // Piece b not taken yet (the second thread is still waking up, or busy elsewhere): take it
  // back and run it here, now, rather than wait for that thread to get to it.
  int expected = kOffered;
  if (state_.compare_exchange_strong(expected, kIdle, std::memory_order_acq_rel)) {
    b(b_context);
    pieces_taken_back_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  for (int i = 0; i < kSpins; ++i) {
    if (state_.load(std::memory_order_acquire) == kDone) {
      state_.store(kIdle, std::memory_order_relaxed);
      return;
    }
    pause();
  }
  for (;;) {
    const std::uint32_t seen = done_bell_.seen();
    if (state_.load(std::memory_order_acquire) == kDone) {
      state_.store(kIdle, std::memory_order_relaxed);
      return;
    }
    (void)done_bell_.waitFor(seen, kWaitSlice_ns);
  }
}

void ParallelWorker::run(const std::atomic<bool>& stop) {
  running_.store(true, std::memory_order_release);
  for (;;) {
    const std::uint32_t seen = request_bell_.seen();
    int expected = kOffered;
    if (state_.compare_exchange_strong(expected, kTaken, std::memory_order_acq_rel)) {
      task_(context_);
      pieces_run_.fetch_add(1, std::memory_order_relaxed);
      state_.store(kDone, std::memory_order_release);
      done_bell_.ring();
      continue;
    }
    if (stop.load(std::memory_order_acquire)) {
      break;
    }
    if (anticipating_.exchange(false, std::memory_order_acq_rel)) {
      // A piece is likely soon: poll for it (or for the stop) rather than sleep.
      const std::int64_t deadline_ns = common::monotonicNowNs() + kAnticipation_ns;
      polling_.store(true, std::memory_order_release);
      for (int i = 1; state_.load(std::memory_order_acquire) != kOffered &&
                      !stop.load(std::memory_order_acquire);
           ++i) {
        if (i % kSpinsPerClockRead == 0) {
          if (common::monotonicNowNs() >= deadline_ns) {
            break;
          }
          // Not a core's hog: another thread that this one's CPU may run gets it now (under
          // SCHED_FIFO, one of the same priority: the estimation thread, if the scheduler put
          // both here).
          (void)sched_yield();
        }
        pause();
      }
      polling_.store(false, std::memory_order_release);
      continue;
    }
    (void)request_bell_.waitFor(seen, 100'000'000);
  }
  running_.store(false, std::memory_order_release);
}

}  // namespace divsnav::daemon
