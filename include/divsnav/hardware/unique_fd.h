#pragma once

#include <unistd.h>

#include <utility>

namespace divsnav::hw {

/// \brief Owns one file descriptor and closes it on destruction: the RAII fd of the device
/// wrappers (as libcamera's UniqueFD).
///
/// Move-only; a moved-from or default-constructed UniqueFd holds no descriptor (-1). Public
/// because device classes hold one as a private member. Thread safety: none, like the int it
/// wraps. Every method is real-time safe; only reset() and the destructor make a syscall
/// (close(2), not retried on EINTR: Linux frees the descriptor either way).
class UniqueFd {
 public:
  /// \brief Holds no descriptor.
  UniqueFd() = default;
  /// \brief Takes ownership of \a fd (a negative value: none).
  explicit UniqueFd(int fd) noexcept : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) {
      reset(other.release());
    }
    return *this;
  }

  /// \brief The descriptor, still owned (-1 when none).
  [[nodiscard]] int get() const noexcept { return fd_; }
  /// \brief True when a descriptor is held.
  [[nodiscard]] bool valid() const noexcept { return fd_ >= 0; }
  /// \brief Gives the descriptor up without closing it. \return it (-1 when none); the caller
  /// now owns it.
  [[nodiscard]] int release() noexcept { return std::exchange(fd_, -1); }
  /// \brief Closes the held descriptor (if any, and unless it is \a fd) and holds \a fd instead.
  void reset(int fd = -1) noexcept {
    const int old = std::exchange(fd_, fd);
    if (old >= 0 && old != fd) {
      ::close(old);
    }
  }

 private:
  int fd_ = -1;
};

}  // namespace divsnav::hw
