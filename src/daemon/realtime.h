#pragma once

#include <string>

namespace divsnav::daemon {

/// \brief Locks the process's memory (mlockall(MCL_CURRENT | MCL_FUTURE)) so that no page of a
/// real-time thread is ever paged out. \return "" on success, else why not (a warning: the
/// daemon runs on without it).
[[nodiscard]] std::string lockMemory();

/// \brief Gives the calling thread SCHED_FIFO at \a priority (1 … 99) and the name \a name
/// (≤ 15 characters, for top/ps). \return "" on success, else why not (a warning: the thread
/// keeps normal scheduling). Call at the start of the thread, before its loop.
[[nodiscard]] std::string makeRealtime(const char* name, int priority);

/// \brief Names the calling thread (≤ 15 characters) without changing its scheduling.
void nameThread(const char* name);

}  // namespace divsnav::daemon

namespace divsnav::daemon {

/// \brief Marks the calling thread as one of the daemon's real-time threads (capture, CAN
/// receive, estimation, command), from the start of its loop on; the allocation-counting test
/// counts what such threads allocate.
void markRealtimeThread();
/// \brief Whether the calling thread was marked (real-time safe: reads a thread_local).
[[nodiscard]] bool isRealtimeThread();

}  // namespace divsnav::daemon
