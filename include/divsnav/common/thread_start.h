#pragma once

/// \file
/// \brief Starting a thread whose set-up (name, CPU, priority) is done before the call returns.

#include <future>
#include <thread>
#include <utility>

namespace divsnav::common {

/// \brief Starts a thread that runs \a setup, then \a body, and returns once \a setup has
/// returned on it: whoever looks at the thread next (a test listing a process's threads, a
/// caller that assumes its priority) sees it as \a setup left it, not as it began. \a setup
/// runs on the new thread (a thread names, pins and schedules itself) and must not throw.
/// Allocates (the thread, its hand-over): not for a real-time path.
template <typename Setup, typename Body>
[[nodiscard]] std::thread startThread(Setup&& setup, Body&& body) {
  std::promise<void> configured;
  std::future<void> ready = configured.get_future();
  std::thread thread([setup = std::forward<Setup>(setup), body = std::forward<Body>(body),
                      configured = std::move(configured)]() mutable {
    setup();
    // Given up here, so that the body runs with nothing of the hand-over left to free.
    std::promise<void>(std::move(configured)).set_value();
    body();
  });
  ready.wait();
  return thread;
}

}  // namespace divsnav::common
