#pragma once
// A bounded single-producer single-consumer ring of variable-length byte records: how the
// real-time threads hand the flight recorder messages whose size is only known at configure
// time (change vectors of d bins, shift vectors, image thumbnails) without a slot per largest
// case. Header-only; the one allocation is the constructor's.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>

#include "divsnav/pipeline/spsc_ring.h"

namespace divsnav::pipeline {

/// \brief A FIFO of byte records for exactly **one writer thread and one reader thread**.
///
/// Each record is stored contiguously as a 4-byte length and its bytes, padded to 8 bytes; a
/// record that would run past the end of the buffer starts again at its beginning (the tail is
/// skipped). tryReserve()/commit() let the writer build a record in place (no copy through a
/// temporary); peek()/pop() let the reader use it in place. Every method but the constructor is
/// wait-free and real-time safe (no allocation, no lock, no system call).
///
/// Memory ordering as SpscRing: a release store of the write index publishes a record, a
/// release store of the read index frees its space.
/// The two indices sit on cache lines of their own: no false sharing between the threads.
// NOLINTNEXTLINE(clang-analyzer-optin.performance.Padding): the cache-line separation.
class SpscByteRing {
 public:
  /// \param[in] capacity_bytes the buffer's size, rounded up to a multiple of 8; at least 64.
  /// Allocates (construct it before the real-time path starts).
  explicit SpscByteRing(std::size_t capacity_bytes)
      : capacity_(roundUp(capacity_bytes < 64 ? 64 : capacity_bytes)),
        buffer_(std::make_unique<std::byte[]>(capacity_)) {}
  SpscByteRing(const SpscByteRing&) = delete;
  SpscByteRing& operator=(const SpscByteRing&) = delete;
  SpscByteRing(SpscByteRing&&) = delete;
  SpscByteRing& operator=(SpscByteRing&&) = delete;
  ~SpscByteRing() = default;

  /// \brief The largest record tryReserve() can ever grant, bytes.
  [[nodiscard]] std::size_t maxRecordBytes() const noexcept { return capacity_ / 2 - kLength; }

  /// \brief Reserves \a size bytes for the next record. Writer thread only.
  /// \return the record's bytes to fill, or an empty span when the ring has no room now (or
  /// \a size exceeds maxRecordBytes()): nothing changed, the caller counts the drop. The record
  /// is invisible to the reader until commit().
  [[nodiscard]] std::span<std::byte> tryReserve(std::size_t size) noexcept {
    if (size > maxRecordBytes()) {
      return {};
    }
    const std::size_t write = write_index_.load(std::memory_order_relaxed);
    const std::size_t at = write % capacity_;
    const std::size_t need = roundUp(kLength + size);
    const std::size_t skip = at + need > capacity_ ? capacity_ - at : 0;
    if (!hasRoom(write, skip + need)) {
      return {};
    }
    pending_skip_ = skip;
    pending_size_ = size;
    return {buffer_.get() + (skip == 0 ? at : 0) + kLength, size};
  }

  /// \brief Publishes the record the last tryReserve() granted. Writer thread only.
  void commit() noexcept {
    std::size_t write = write_index_.load(std::memory_order_relaxed);
    if (pending_skip_ != 0) {
      storeLength(write % capacity_, kWrapMarker);
      write += pending_skip_;
    }
    storeLength(write % capacity_, static_cast<std::uint32_t>(pending_size_));
    write_index_.store(write + roundUp(kLength + pending_size_), std::memory_order_release);
    pending_skip_ = 0;
  }

  /// \brief Appends \a head followed by \a tail as one record. Writer thread only.
  /// \return false when there was no room (nothing changed).
  [[nodiscard]] bool tryPush(std::span<const std::byte> head,
                             std::span<const std::byte> tail = {}) noexcept {
    const std::span<std::byte> out = tryReserve(head.size() + tail.size());
    if (out.empty() && head.size() + tail.size() != 0) {
      return false;
    }
    if (!head.empty()) {
      std::memcpy(out.data(), head.data(), head.size());
    }
    if (!tail.empty()) {
      std::memcpy(out.data() + head.size(), tail.data(), tail.size());
    }
    commit();
    return true;
  }

  /// \brief The oldest record, in place.
  /// Reader thread only. The bytes stay valid until pop().
  /// \param[out] record the record's bytes (possibly empty: a zero-length record).
  /// \return false when the ring is empty.
  [[nodiscard]] bool peek(std::span<const std::byte>& record) noexcept {
    std::size_t read = read_index_.load(std::memory_order_relaxed);
    if (read == write_index_cache_) {
      write_index_cache_ = write_index_.load(std::memory_order_acquire);
      if (read == write_index_cache_) {
        return false;
      }
    }
    std::uint32_t length = loadLength(read % capacity_);
    if (length == kWrapMarker) {
      read += capacity_ - read % capacity_;
      read_index_.store(read, std::memory_order_release);
      length = loadLength(0);
    }
    record = {buffer_.get() + read % capacity_ + kLength, length};
    peeked_bytes_ = roundUp(kLength + length);
    return true;
  }

  /// \brief Frees the record the last successful peek() returned. Reader thread only.
  void pop() noexcept {
    const std::size_t read = read_index_.load(std::memory_order_relaxed);
    read_index_.store(read + peeked_bytes_, std::memory_order_release);
    peeked_bytes_ = 0;
  }

 private:
  static constexpr std::size_t kLength = sizeof(std::uint32_t);
  static constexpr std::uint32_t kWrapMarker = 0xFFFFFFFFu;

  static constexpr std::size_t roundUp(std::size_t n) noexcept { return (n + 7) & ~std::size_t{7}; }

  [[nodiscard]] bool hasRoom(std::size_t write, std::size_t bytes) noexcept {
    if (capacity_ - (write - read_index_cache_) >= bytes) {
      return true;
    }
    read_index_cache_ = read_index_.load(std::memory_order_acquire);
    return capacity_ - (write - read_index_cache_) >= bytes;
  }
  void storeLength(std::size_t at, std::uint32_t length) noexcept {
    std::memcpy(buffer_.get() + at, &length, kLength);
  }
  [[nodiscard]] std::uint32_t loadLength(std::size_t at) const noexcept {
    std::uint32_t length = 0;
    std::memcpy(&length, buffer_.get() + at, kLength);
    return length;
  }

  const std::size_t capacity_;
  const std::unique_ptr<std::byte[]> buffer_;
  // Writer side.
  alignas(kCacheLineBytes) std::atomic<std::size_t> write_index_{0};
  std::size_t read_index_cache_ = 0;
  std::size_t pending_skip_ = 0;
  std::size_t pending_size_ = 0;
  // Reader side.
  alignas(kCacheLineBytes) std::atomic<std::size_t> read_index_{0};
  std::size_t write_index_cache_ = 0;
  std::size_t peeked_bytes_ = 0;
};

}  // namespace divsnav::pipeline
