#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "divsnav/core/image_view.h"

namespace divsnav::bench {

/// \brief A pool of distinct 8-bit frames that look, to a difference pass, like a camera's: a
/// scene with the statistics of natural images, slowly zoomed into (a robot driving towards
/// it), with sensor noise.
///
/// The scene is a dead-leaves image — opaque discs of random grey level whose radii follow the
/// r⁻³ law that gives natural images their scale invariance (Lee, Mumford & Huang 2001) — seen
/// through slightly blurred optics, with a soft illumination gradient. Frame k is that scene
/// zoomed by (1 + kZoomStep)^k about its centre (bilinear), plus independent Gaussian noise of
/// σ = kNoiseSigma grey levels, rounded and saturated. The zoom goes in and back out
/// (ping-pong), so every pair of consecutive frames in the pool, the wrap included, is one zoom
/// step apart: |a − b| is mostly small (noise, slight motion) with heavy tails at edges, as a
/// real camera's is. The distinct frames are repeated until the pool is twice the last-level
/// cache (within 256 MB … 2 GB), so each frame comes from memory as a DMA'd buffer would.
class CameraFrames {
 public:
  /// Zoom per frame: 0.5 %, what a scene 3 m ahead does when the robot drives 1.5 cm.
  static constexpr double kZoomStep = 0.005;
  /// Sensor noise, grey levels (one standard deviation).
  static constexpr double kNoiseSigma = 2.0;
  /// Distinct frames (zoom in, then out): 1.005^(120/2) ≈ 1.35× at the deepest.
  static constexpr std::size_t kDistinctFrames = 120;

  CameraFrames(int width, int height);

  [[nodiscard]] std::size_t size() const { return count_; }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] std::uint8_t* frame(std::size_t i) const {
    return data_.get() + (i % count_) * frame_bytes_;
  }
  [[nodiscard]] core::ImageView view(std::size_t i) const {
    return {frame(i), width_, height_, width_};
  }

 private:
  int width_;
  int height_;
  std::size_t frame_bytes_;
  std::size_t count_ = 0;
  std::unique_ptr<std::uint8_t[]> data_;
};

}  // namespace divsnav::bench
