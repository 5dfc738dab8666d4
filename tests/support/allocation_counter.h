#pragma once

#include <cstddef>
#include <cstdint>

namespace divsnav::test {

/// \brief Heap allocations made so far by the whole process (operator new and friends).
/// Counting works in a test executable that links the `divsnav_test_allocation_counter`
/// object library, which replaces the global allocation functions; one such executable per
/// real-time path, since the replacement is process-wide.
[[nodiscard]] std::uint64_t allocations();

/// \brief Heap allocations made so far by the calling thread only.
[[nodiscard]] std::uint64_t threadAllocations();

}  // namespace divsnav::test
