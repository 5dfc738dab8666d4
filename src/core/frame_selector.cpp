#include "divsnav/core/frame_selector.h"

namespace divsnav::core {

bool FrameSelector::offer(double distance_m) {
  switch (state_) {
    case State::kIdle:
      // The first frame only fixes the reference: whether the robot moves is known at the next.
      state_ = State::kWaitingForMotion;
      previous_m_ = distance_m;
      return false;
    case State::kWaitingForMotion: {
      const bool moving = distance_m > previous_m_;
      previous_m_ = distance_m;
      if (!moving) {
        return false;
      }
      state_ = State::kTracking;
      last_selected_m_ = distance_m;
      return true;  // p(t, 1) = t: the first frame taken while moving
    }
    case State::kTracking: {
      const bool moving = distance_m > previous_m_;
      previous_m_ = distance_m;
      if (!moving || distance_m - last_selected_m_ < selection_distance_m_) {
        return false;
      }
      last_selected_m_ = distance_m;
      return true;
    }
  }
  return false;
}

}  // namespace divsnav::core
