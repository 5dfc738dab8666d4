#include "camera_frames.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace divsnav::bench {
namespace {

// Dead leaves: discs dropped front to back until the image is covered, radii r ∈ [r_min, r_max]
// with density ∝ r⁻³ (drawn by inverting its distribution function). Drawing back to front
// with painter's order is the same image: the last disc drawn is the front one.
cv::Mat deadLeaves(int width, int height, std::mt19937& rng) {
  cv::Mat scene(height, width, CV_8UC1, cv::Scalar(128));
  const double r_min = 1.5;
  const double r_max = 0.25 * std::min(width, height);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> grey(16, 240);
  // P(R > r) ∝ r⁻² − r_max⁻²: r = (r_min⁻² − u (r_min⁻² − r_max⁻²))^(−1/2).
  const double a = 1.0 / (r_min * r_min);
  const double b = 1.0 / (r_max * r_max);
  // Enough discs to cover the image six times over on average (E[πr²] = 2π ln(r_max/r_min)
  // / (r_min⁻² − r_max⁻²)): the discs drawn last, the front ones, then cover it all.
  const double mean_area = 2.0 * std::numbers::pi * std::log(r_max / r_min) / (a - b);
  const auto discs = static_cast<std::size_t>(6.0 * width * height / mean_area);
  for (std::size_t n = 0; n < discs; ++n) {
    const double r = 1.0 / std::sqrt(a - unit(rng) * (a - b));
    const cv::Point centre(static_cast<int>(unit(rng) * width),
                           static_cast<int>(unit(rng) * height));
    cv::circle(scene, centre, static_cast<int>(std::lround(r)), cv::Scalar(grey(rng)), cv::FILLED,
               cv::LINE_AA);
  }
  // Optics: a slight blur. Light: a gradient of ±15 % across the view.
  cv::GaussianBlur(scene, scene, cv::Size(0, 0), 0.8);
  cv::Mat shaded;
  scene.convertTo(shaded, CV_32F);
  for (int y = 0; y < height; ++y) {
    auto* row = shaded.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      row[x] *= static_cast<float>(0.85 + 0.3 * (0.6 * x / width + 0.4 * y / height));
    }
  }
  shaded.convertTo(scene, CV_8U);
  return scene;
}

}  // namespace

CameraFrames::CameraFrames(int width, int height)
    : width_(width),
      height_(height),
      frame_bytes_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
  long cache = sysconf(_SC_LEVEL3_CACHE_SIZE);
  if (cache <= 0) {
    cache = 64L << 20;
  }
  const std::size_t pool_bytes =
      std::clamp<std::size_t>(2 * static_cast<std::size_t>(cache), 256U << 20, 2048U << 20);
  count_ = std::max<std::size_t>(2 * kDistinctFrames, pool_bytes / frame_bytes_);
  data_.reset(new std::uint8_t[count_ * frame_bytes_]);

  std::mt19937 rng(42);
  // The scene at twice the frame's resolution: zooming in never runs out of detail.
  const cv::Mat scene = deadLeaves(2 * width, 2 * height, rng);
  const std::size_t half = kDistinctFrames / 2;
  cv::Mat zoomed;
  cv::Mat noise(height, width, CV_32F);
  cv::Mat noisy;
  cv::Mat out;
  std::vector<cv::Mat> distinct;
  distinct.reserve(kDistinctFrames);
  for (std::size_t k = 0; k < kDistinctFrames; ++k) {
    const std::size_t depth = k < half ? k : kDistinctFrames - k;  // in, then back out
    // Frame pixel (x, y) sees scene point centre + ((x, y) − frame centre) / zoom: the
    // scene's middle half at zoom 1, a smaller part of it as the zoom grows.
    const double inverse = 1.0 / std::pow(1.0 + kZoomStep, static_cast<double>(depth));
    const cv::Mat map = (cv::Mat_<double>(2, 3) << inverse, 0.0, width - 0.5 * width * inverse, 0.0,
                         inverse, height - 0.5 * height * inverse);
    cv::warpAffine(scene, zoomed, map, cv::Size(width, height),
                   cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
    cv::randn(noise, 0.0, kNoiseSigma);
    zoomed.convertTo(noisy, CV_32F);
    noisy += noise;
    noisy.convertTo(out, CV_8U);  // rounds and saturates
    distinct.push_back(out.clone());
  }
  for (std::size_t i = 0; i < count_; ++i) {
    std::memcpy(frame(i), distinct[i % distinct.size()].data, frame_bytes_);
  }
}

}  // namespace divsnav::bench
