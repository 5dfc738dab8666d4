// Replaces the global allocation functions to count the allocations a test makes, in the
// whole process and per thread: real-time paths must make none after start-up. Linked (as an
// object library) into the executables that check a real-time path.
#include "allocation_counter.h"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {

std::atomic<std::uint64_t> g_allocations{0};
thread_local std::uint64_t t_allocations = 0;
std::atomic<bool (*)()> g_filter{nullptr};
std::atomic<std::uint64_t> g_filtered{0};

// Out of line, so that GCC does not pair an inlined new with free() and warn about a
// mismatched allocation (-Wmismatched-new-delete).
[[gnu::noinline]] void* acquire(std::size_t size, std::size_t alignment) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
  if (bool (*filter)() = g_filter.load(std::memory_order_relaxed); filter != nullptr && filter()) {
    g_filtered.fetch_add(1, std::memory_order_relaxed);
  }
  if (size == 0) {
    size = 1;
  }
  if (alignment <= alignof(std::max_align_t)) {
    return std::malloc(size);
  }
  return std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
}

[[gnu::noinline]] void release(void* p) noexcept {
  std::free(p);
}

void* acquireOrThrow(std::size_t size, std::size_t alignment) {
  if (void* p = acquire(size, alignment)) {
    return p;
  }
  throw std::bad_alloc();
}

constexpr std::size_t kDefault = alignof(std::max_align_t);

}  // namespace

namespace divsnav::test {
std::uint64_t allocations() {
  return g_allocations.load(std::memory_order_relaxed);
}
std::uint64_t threadAllocations() {
  return t_allocations;
}
void setAllocationFilter(bool (*filter)()) {
  g_filter.store(filter, std::memory_order_relaxed);
}
std::uint64_t filteredAllocations() {
  return g_filtered.load(std::memory_order_relaxed);
}
}  // namespace divsnav::test

void* operator new(std::size_t size) {
  return acquireOrThrow(size, kDefault);
}
void* operator new[](std::size_t size) {
  return acquireOrThrow(size, kDefault);
}
void* operator new(std::size_t size, std::align_val_t a) {
  return acquireOrThrow(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return acquireOrThrow(size, static_cast<std::size_t>(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return acquire(size, kDefault);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return acquire(size, kDefault);
}
void operator delete(void* p) noexcept {
  release(p);
}
void operator delete[](void* p) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  release(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  release(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  release(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  release(p);
}
