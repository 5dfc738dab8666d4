#pragma once

namespace divsnav::core {

/// \brief Frame selection by travelled distance, p(t, k) of eq. 14.
///
/// Frames arrive with the encoder distance travelled at their capture time. The first frame
/// after a time zero is selected (eq. 1, p(t, 1) = t); afterwards a frame is selected when the
/// distance travelled since the last selected frame reaches q. A stationary robot's distance
/// does not grow, so none of its frames is selected until it has moved q again: successive
/// selected frames are always at least q apart, which is what lets eq. 3 hold.
///
/// State: idle (no frame since time zero) → tracking. reset() returns to idle.
/// Real-time safe: no allocation, no I/O. Not thread-safe.
class FrameSelector {
 public:
  /// \param[in] selection_distance_m q, metres; must be > 0.
  explicit FrameSelector(double selection_distance_m = 0.015)
      : selection_distance_m_(selection_distance_m) {}

  /// \brief Offers a frame captured when the travelled distance was \a distance_m.
  /// \param[in] distance_m path length travelled since an arbitrary origin, metres,
  ///            non-decreasing from call to call.
  /// \return true when the frame is selected.
  [[nodiscard]] bool offer(double distance_m);

  /// \brief Forgets every frame: the next frame offered is selected (time zero).
  void reset() { state_ = State::kIdle; }

  /// \brief Distance of the last selected frame, metres (0 before any selection).
  [[nodiscard]] double lastSelectedDistance() const { return last_selected_m_; }

 private:
  enum class State { kIdle, kTracking };
  double selection_distance_m_;
  State state_ = State::kIdle;
  double last_selected_m_ = 0.0;
};

}  // namespace divsnav::core
