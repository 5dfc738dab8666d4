#pragma once

namespace divsnav::nav {

/// \brief Runs two independent pieces of one stage step, at the same time where it can.
///
/// A stage stays a plain object with no threads of its own: it hands the two pieces to the
/// runner its owner gave it, and gets them back done. With no runner they run one after the other
/// on the caller's thread; divsd gives the estimation stage a runner with a second real-time
/// thread, so a frame's floor profile is computed beside its DiVS update and the capture-to-command
/// latency is the longer of the two, not their sum. The pieces touch disjoint state, so the results
/// are the same bit for bit either way.
///
/// Real-time contract for implementations: runBoth() allocates nothing, takes no lock and does
/// no I/O (a futex to wake and wait is allowed).
class ParallelRunner {
 public:
  using Task = void (*)(void* context);
  ParallelRunner() = default;
  ParallelRunner(const ParallelRunner&) = delete;
  ParallelRunner& operator=(const ParallelRunner&) = delete;
  ParallelRunner(ParallelRunner&&) = delete;
  ParallelRunner& operator=(ParallelRunner&&) = delete;
  virtual ~ParallelRunner() = default;
  /// \brief Runs a(a_context) and b(b_context); returns when both have returned.
  virtual void runBoth(Task a, void* a_context, Task b, void* b_context) = 0;
};

}  // namespace divsnav::nav
