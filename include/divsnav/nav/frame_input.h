#pragma once

#include "divsnav/core/image_view.h"
#include "divsnav/msg/messages.h"

namespace divsnav::nav {

/// \brief One camera frame as the teach and estimation stages take it: the pixels (borrowed
/// for the call), their metadata and the odometry at the frame's capture time.
struct FrameInput {
  core::ImageView image;
  msg::FrameMeta meta;
  msg::Odometry odometry;  ///< at meta.timestamp_ns (interpolated from the odometry history)
};

}  // namespace divsnav::nav
