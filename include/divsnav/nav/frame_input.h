#pragma once

#include <cstdint>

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

/// \brief The FrameInput of \a image captured at \a timestamp_ns (driver frame \a sequence),
/// with \a odometry at that time. Real-time safe.
[[nodiscard]] inline FrameInput makeFrameInput(const core::ImageView& image,
                                               std::int64_t timestamp_ns,
                                               const msg::Odometry& odometry,
                                               std::uint64_t sequence = 0) {
  FrameInput input;
  input.image = image;
  input.meta.timestamp_ns = timestamp_ns;
  input.meta.sequence = sequence;
  input.meta.width_px = image.width;
  input.meta.height_px = image.height;
  input.odometry = odometry;
  return input;
}

}  // namespace divsnav::nav
