#include "divsnav/common/cpu_affinity.h"

#include <pthread.h>
#include <sched.h>

namespace divsnav::common {

std::optional<AllowedCpus> allowedCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) {
    return std::nullopt;
  }
  AllowedCpus out;
  out.count = CPU_COUNT(&set);
  if (out.count == 0) {
    return std::nullopt;
  }
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &set)) {
      out.first = cpu;
      break;
    }
  }
  return out;
}

bool pinCurrentThread(int cpu) {
  if (cpu < 0 || cpu >= CPU_SETSIZE) {
    return false;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

}  // namespace divsnav::common
