#pragma once

// A latest-value slot: how the DiVS pipeline hands its newest drift estimate to the motor
// command loop (DESIGN.md §3). Header-only, no Linux headers, no allocation, never blocks.

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

#include "divsnav/pipeline/spsc_ring.h"  // kCacheLineBytes

namespace divsnav::pipeline {

/// \brief The most recent value one thread publishes, for exactly **one writer thread and one
/// reader thread; any other use is invalid** (a second writer or a second reader is a data
/// race). Older values are overwritten, never queued: use SpscRing when every value matters.
///
/// A triple buffer: three slots, of which the writer owns one (it fills it), the reader owns
/// one (it copies out of it), and the third is the hand-over slot, named by one atomic byte
/// that also says whether it holds a value the reader has not taken yet. write() fills its
/// slot and swaps it with the hand-over slot (one atomic exchange, release: the value is
/// complete before the swap is visible); read() swaps its slot with the hand-over slot only
/// when that is newer (acquire: it sees the whole value). Neither side ever touches a slot the
/// other owns, so a read can never be torn and there is nothing for a sanitizer to flag.
/// Both write() and read() are wait-free and real-time safe (no allocation, lock or system
/// call); neither waits for the other.
///
/// Every written value carries a version: 1 for the first write(), then 2, 3, …; a reader tells
/// a new value from one it has seen by comparing versions, and versions a reader sees never
/// decrease.
///
/// \tparam T the value type: trivially copyable (a fixed-size message struct), default
/// constructible.
template <typename T>
class LatestSlot {
  static_assert(std::is_trivially_copyable_v<T>,
                "LatestSlot<T>: T must be trivially copyable (a fixed-size message struct)");
  static_assert(std::is_default_constructible_v<T>,
                "LatestSlot<T>: T must be default constructible (the slots are built up front)");
  static_assert(std::atomic<std::uint8_t>::is_always_lock_free,
                "LatestSlot needs lock-free std::atomic<std::uint8_t> to be real-time safe");

 public:
  LatestSlot() = default;
  LatestSlot(const LatestSlot&) = delete;
  LatestSlot& operator=(const LatestSlot&) = delete;
  LatestSlot(LatestSlot&&) = delete;
  LatestSlot& operator=(LatestSlot&&) = delete;
  ~LatestSlot() = default;

  /// \brief Publishes a copy of \a value as the latest one. Writer thread only. Wait-free,
  /// real-time safe.
  /// \return the version given to \a value (1 for the first write, then one more each time).
  std::uint64_t write(const T& value) noexcept {
    Slot& slot = slots_[writer_slot_];
    slot.value = value;
    slot.version = ++written_;
    const std::uint8_t previous = hand_over_.exchange(
        static_cast<std::uint8_t>(writer_slot_ | kFresh), std::memory_order_acq_rel);
    writer_slot_ = previous & kSlotMask;
    return written_;
  }

  /// \brief Copies the latest complete value into \a value. Reader thread only. Wait-free,
  /// real-time safe.
  /// \param[out] value the latest value; untouched while nothing has been written.
  /// \return its version (compare with the last one seen to tell a new value from an old one),
  /// or 0 when nothing has been written yet.
  [[nodiscard]] std::uint64_t read(T& value) noexcept {
    // Relaxed is enough to decide: the exchange below is what synchronises with the writer.
    if ((hand_over_.load(std::memory_order_relaxed) & kFresh) != 0) {
      const std::uint8_t previous =
          hand_over_.exchange(static_cast<std::uint8_t>(reader_slot_), std::memory_order_acq_rel);
      reader_slot_ = previous & kSlotMask;
    }
    const Slot& slot = slots_[reader_slot_];
    if (slot.version != 0) {
      value = slot.value;
    }
    return slot.version;
  }

 private:
  struct Slot {
    T value{};
    std::uint64_t version = 0;  ///< 0: never written
  };
  static constexpr std::uint8_t kSlotMask = 0x3;  ///< hand_over_: the hand-over slot, 0 … 2
  static constexpr std::uint8_t kFresh = 0x4;     ///< hand_over_: it holds an untaken value

  // Each slot on its own cache line(s): the writer filling its slot never invalidates the line
  // the reader copies from. The hand-over byte is the only line both threads write.
  struct alignas(kCacheLineBytes) PaddedSlot : Slot {};
  std::array<PaddedSlot, 3> slots_{};
  alignas(kCacheLineBytes) std::atomic<std::uint8_t> hand_over_{2};
  // The writer's own state, on its own line…
  alignas(kCacheLineBytes) unsigned writer_slot_ = 0;
  std::uint64_t written_ = 0;
  // … and the reader's.
  alignas(kCacheLineBytes) unsigned reader_slot_ = 1;
};

}  // namespace divsnav::pipeline
