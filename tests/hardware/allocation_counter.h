#pragma once

#include <cstddef>
#include <cstdint>

namespace divsnav::test {

/// \brief Heap allocations made so far by the calling thread (operator new and friends).
/// Counting works in a test executable that links allocation_counter.cpp, which replaces
/// the global operator new; other threads' allocations are not counted.
[[nodiscard]] std::uint64_t threadAllocations();

}  // namespace divsnav::test
