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
/// \brief From now on, also counts the allocations for which \a filter() (called in the
/// allocating thread; must not allocate) is true, e.g. "this is a real-time thread" (null: none).
void setAllocationFilter(bool (*filter)());
/// \brief Allocations counted through the filter so far.
[[nodiscard]] std::uint64_t filteredAllocations();

}  // namespace divsnav::test
