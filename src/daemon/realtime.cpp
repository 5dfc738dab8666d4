#include "realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace divsnav::daemon {

std::string lockMemory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int e = errno;
    return std::string("mlockall failed (") + std::strerror(e) +
           "): memory may be paged out; raise LimitMEMLOCK or run with CAP_IPC_LOCK";
  }
  return {};
}

void nameThread(const char* name) {
  (void)pthread_setname_np(pthread_self(), name);
}

std::string makeRealtime(const char* name, int priority) {
  nameThread(name);
  sched_param param{};
  param.sched_priority = priority;
  const int r = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (r != 0) {
    return std::string("thread ") + name + ": SCHED_FIFO priority " + std::to_string(priority) +
           " refused (" + std::strerror(r) +
           "), running with normal scheduling; raise LimitRTPRIO or run with CAP_SYS_NICE";
  }
  return {};
}

}  // namespace divsnav::daemon

namespace divsnav::daemon {

namespace {
thread_local bool t_realtime_thread = false;
}  // namespace

void markRealtimeThread() {
  t_realtime_thread = true;
}

bool isRealtimeThread() {
  return t_realtime_thread;
}

}  // namespace divsnav::daemon
