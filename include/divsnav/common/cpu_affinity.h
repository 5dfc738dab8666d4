#pragma once

/// \file
/// \brief Which CPUs this process may run on, and pinning the calling thread to one of them.

#include <optional>

namespace divsnav::common {

/// \brief A thread's affinity mask, summarised.
struct AllowedCpus {
  int first = 0;  ///< lowest CPU number allowed
  int count = 0;  ///< CPUs allowed
};

/// \brief The lowest-numbered CPU in the calling thread's affinity mask and how many the
/// mask holds. \return nullopt when the mask cannot be read.
[[nodiscard]] std::optional<AllowedCpus> allowedCpus();

/// \brief Restricts the calling thread to CPU \a cpu. \return false when the kernel refuses
/// (no such CPU, or outside the process's cpuset); the thread's affinity is then unchanged.
bool pinCurrentThread(int cpu);

}  // namespace divsnav::common
