#pragma once

// Private to src/hardware: only .cpp files use it, no public header needs it.

#include <type_traits>
#include <utility>

namespace divsnav::hw {

/// \brief Runs a function when the scope ends, unless release()d first: undoes partial work on
/// every failure path of a multi-step operation, each of which is then a plain return.
///
///   ScopeExit undo([this] { releaseDevice(); });
///   if (!stepOne()) return ...;   // undone
///   undo.release();               // success: keep it all
///
/// Neither copyable nor movable. Real-time safe when the function is.
template <typename F>
class ScopeExit {
  static_assert(std::is_invocable_v<F&>, "ScopeExit needs a function callable without arguments");

 public:
  explicit ScopeExit(F f) noexcept(std::is_nothrow_move_constructible_v<F>) : f_(std::move(f)) {}
  ~ScopeExit() {
    if (armed_) {
      f_();
    }
  }
  ScopeExit(const ScopeExit&) = delete;
  ScopeExit& operator=(const ScopeExit&) = delete;
  ScopeExit(ScopeExit&&) = delete;
  ScopeExit& operator=(ScopeExit&&) = delete;

  /// \brief Dismisses the guard: the function will not run.
  void release() noexcept { armed_ = false; }

 private:
  F f_;
  bool armed_ = true;
};

template <typename F>
ScopeExit(F) -> ScopeExit<F>;

}  // namespace divsnav::hw
