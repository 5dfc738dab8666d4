#include "divsnav/core/frame_selector.h"

namespace divsnav::core {

bool FrameSelector::offer(double distance_m) {
  if (state_ == State::kIdle || distance_m - last_selected_m_ >= selection_distance_m_) {
    state_ = State::kTracking;
    last_selected_m_ = distance_m;
    return true;
  }
  return false;
}

}  // namespace divsnav::core
