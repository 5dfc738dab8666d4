#pragma once

// A bounded single-producer single-consumer ring: how the daemon's threads hand each other
// messages (DESIGN.md §3). Header-only, no Linux headers, no allocation, never blocks.

#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace divsnav::pipeline {

/// \brief The cache line size the ring pads to. 64 bytes on every x86-64 and on the Arm cores
/// we target; std::hardware_destructive_interference_size is not used because GCC warns that
/// its value may change between compiler versions (-Winterference-size), which would make the
/// layout of a header-only type depend on the compiler that included it.
inline constexpr std::size_t kCacheLineBytes = 64;

/// \brief A bounded FIFO for exactly **one writer thread and one reader thread; any other use
/// is invalid** (two threads calling tryPush(), or two calling tryPop(), is a data race).
///
/// All \a Capacity slots are usable: tryPush() fails only when \a Capacity elements are
/// queued. The slots live inside the object (no allocation ever, not even at construction), so
/// a large ring belongs on the heap or in static storage, allocated before the real-time path
/// starts. Every method is wait-free and real-time safe: no allocation, no lock, no system call.
///
/// Elements are copied in and out with plain assignment, so \a T must be trivially copyable:
/// the messages the daemon hands between threads are fixed-size structs (STYLE.md habit 8).
///
/// Memory ordering: the writer publishes a slot with a release store of its write index, which
/// the reader's acquire load pairs with before it reads the slot; the reader frees a slot with
/// a release store of its read index, which the writer's acquire load pairs with before it
/// overwrites the slot. Each side keeps a cached copy of the other side's index and re-reads the
/// shared one only when the cache says full (writer) or empty (reader), so in steady state a
/// push or a pop touches no cache line the other thread writes.
///
/// \tparam T the element type: trivially copyable, default constructible.
/// \tparam Capacity the number of slots, at least 1.
template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>,
                "SpscRing<T>: T must be trivially copyable (a fixed-size message struct)");
  static_assert(std::is_default_constructible_v<T>,
                "SpscRing<T>: T must be default constructible (the slots are built up front)");
  static_assert(Capacity >= 1, "SpscRing<T, Capacity>: Capacity must be at least 1");
  static_assert(std::atomic<std::size_t>::is_always_lock_free,
                "SpscRing needs lock-free std::atomic<std::size_t> to be real-time safe");

 public:
  SpscRing() = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  SpscRing(SpscRing&&) = delete;
  SpscRing& operator=(SpscRing&&) = delete;
  ~SpscRing() = default;

  /// \brief Appends a copy of \a value unless the ring is full. Writer thread only.
  /// Wait-free, real-time safe.
  /// \return true when \a value was queued; false when the ring was full (nothing changed: the
  /// caller counts the drop).
  [[nodiscard]] bool tryPush(const T& value) noexcept {
    const std::size_t write = write_index_.load(std::memory_order_relaxed);
    if (write - read_index_cache_ == Capacity) {
      read_index_cache_ = read_index_.load(std::memory_order_acquire);
      if (write - read_index_cache_ == Capacity) {
        return false;
      }
    }
    slots_[write % Capacity] = value;
    write_index_.store(write + 1, std::memory_order_release);
    return true;
  }

  /// \brief Removes the oldest element into \a value unless the ring is empty. Reader thread
  /// only. Wait-free, real-time safe.
  /// \param[out] value the element, when true is returned; untouched otherwise.
  /// \return true when an element was removed; false when the ring was empty.
  [[nodiscard]] bool tryPop(T& value) noexcept {
    const std::size_t read = read_index_.load(std::memory_order_relaxed);
    if (read == write_index_cache_) {
      write_index_cache_ = write_index_.load(std::memory_order_acquire);
      if (read == write_index_cache_) {
        return false;
      }
    }
    value = slots_[read % Capacity];
    read_index_.store(read + 1, std::memory_order_release);
    return true;
  }

  /// \brief The number of queued elements, 0 … capacity(). Exact when called by either end
  /// while the other is idle; an approximation while both run (the other end may push or pop
  /// at any moment). Any thread; wait-free.
  [[nodiscard]] std::size_t sizeApprox() const noexcept {
    // The read index first: the write index is never behind it, so the difference never
    // underflows; it can overshoot while the reader advances, hence the clamp.
    const std::size_t read = read_index_.load(std::memory_order_acquire);
    const std::size_t write = write_index_.load(std::memory_order_acquire);
    const std::size_t size = write - read;
    return size > Capacity ? Capacity : size;
  }

  /// \brief True when no element is queued; the same approximation as sizeApprox().
  [[nodiscard]] bool emptyApprox() const noexcept { return sizeApprox() == 0; }

  /// \brief The number of slots, \a Capacity.
  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  // The indices count pushes and pops since construction (64 bits: they never wrap in practice;
  // if they did, unsigned arithmetic keeps write - read right). Each sits on its own cache line
  // so that the writer's stores never invalidate the line the reader polls, and vice versa.
  /// Written by the writer (release), read by the reader (acquire).
  alignas(kCacheLineBytes) std::atomic<std::size_t> write_index_{0};
  /// The writer's private copy of read_index_, refreshed only when the ring looks full.
  alignas(kCacheLineBytes) std::size_t read_index_cache_ = 0;
  /// Written by the reader (release), read by the writer (acquire).
  alignas(kCacheLineBytes) std::atomic<std::size_t> read_index_{0};
  /// The reader's private copy of write_index_, refreshed only when the ring looks empty.
  alignas(kCacheLineBytes) std::size_t write_index_cache_ = 0;
  // The slots start on a line of their own, and alignas pads the object's size to a whole
  // number of lines, so neither a neighbouring object nor the indices share a line with them.
  alignas(kCacheLineBytes) std::array<T, Capacity> slots_{};
};

}  // namespace divsnav::pipeline
