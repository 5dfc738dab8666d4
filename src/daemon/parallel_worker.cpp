#include "parallel_worker.h"

namespace divsnav::daemon {

namespace {
constexpr int kSpins = 2'000;  // about 20–50 µs of polling before the futex
constexpr std::int64_t kWaitSlice_ns = 10'000'000;
}  // namespace

void ParallelWorker::runBoth(Task a, void* a_context, Task b, void* b_context) {
  if (!running_.load(std::memory_order_acquire)) {
    a(a_context);
    b(b_context);
    return;
  }
  context_ = b_context;
  task_.store(b, std::memory_order_release);
  request_bell_.ring();
  a(a_context);
  for (int i = 0; i < kSpins; ++i) {
    if (task_.load(std::memory_order_acquire) == nullptr) {
      return;
    }
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  for (;;) {
    const std::uint32_t seen = done_bell_.seen();
    if (task_.load(std::memory_order_acquire) == nullptr) {
      return;
    }
    (void)done_bell_.waitFor(seen, kWaitSlice_ns);
  }
}

void ParallelWorker::run(const std::atomic<bool>& stop) {
  running_.store(true, std::memory_order_release);
  for (;;) {
    const std::uint32_t seen = request_bell_.seen();
    const Task task = task_.load(std::memory_order_acquire);
    if (task != nullptr) {
      task(context_);
      pieces_run_.fetch_add(1, std::memory_order_relaxed);
      task_.store(nullptr, std::memory_order_release);
      done_bell_.ring();
      continue;
    }
    if (stop.load(std::memory_order_acquire)) {
      break;
    }
    (void)request_bell_.waitFor(seen, 100'000'000);
  }
  running_.store(false, std::memory_order_release);
}

}  // namespace divsnav::daemon
