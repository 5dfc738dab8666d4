#pragma once

// Synthetic frame generators for trying divs-eval and for the tests: a textured corridor seen
// by a pinhole camera moving forward (real perspective, so near wall texture moves faster than
// far texture: parallax), and random images. Deterministic from their seeds. Header-only; the
// closed-loop simulator (src/sim) has the full renderer — this is the small, fixed scene that
// the core's property tests and `divs-eval synth` share.

#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

namespace divsnav::eval {

/// \brief A straight corridor: walls at y = ±half_width_m, floor z = 0, ceiling z = height_m,
/// an end wall at x = end_m. Surfaces carry a deterministic blocky texture (posters, doors,
/// tiles) with values in [40, 120] so that gains up to ×2 do not saturate.
class CorridorScene {
 public:
  explicit CorridorScene(std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (auto& cell : cells_) {
      cell = 40.0 + 80.0 * u(rng);
    }
  }

  /// \brief Renders the view from (x_m, lateral_m, yaw_rad) into a width × height gray image.
  [[nodiscard]] cv::Mat render(double x_m, double lateral_m, double yaw_rad, int width, int height,
                               double hfov_deg = 60.0) const {
    cv::Mat image(height, width, CV_8UC1);
    const double f = 0.5 * width / std::tan(hfov_deg * M_PI / 360.0);
    const double cx = 0.5 * (width - 1);
    const double cy = 0.5 * (height - 1);
    const double cam_z = 1.0;
    for (int v = 0; v < height; ++v) {
      auto* row = image.ptr<std::uint8_t>(v);
      for (int u = 0; u < width; ++u) {
        // camera frame: forward 1, left −(u − cx)/f, up −(v − cy)/f; then yaw.
        const double fl = -(u - cx) / f;
        const double up = -(v - cy) / f;
        const double dx = std::cos(yaw_rad) - std::sin(yaw_rad) * fl;
        const double dy = std::sin(yaw_rad) + std::cos(yaw_rad) * fl;
        row[u] = static_cast<std::uint8_t>(shade(x_m, lateral_m, cam_z, dx, dy, up));
      }
    }
    return image;
  }

 private:
  static constexpr double kHalfWidth = 1.2;
  static constexpr double kHeight = 2.6;
  static constexpr double kEnd = 40.0;
  static constexpr int kCells = 4096;

  [[nodiscard]] double texture(double a, double b, int surface) const {
    // Cells of 0.25 m × 0.25 m with a value each, plus thin dark frames (edges at many scales).
    const double sa = a / 0.25;
    const double sb = b / 0.25;
    const auto ia = static_cast<long long>(std::floor(sa));
    const auto ib = static_cast<long long>(std::floor(sb));
    const auto hash =
        static_cast<std::size_t>((static_cast<unsigned long long>(ia * 73856093LL) ^
                                  static_cast<unsigned long long>(ib * 19349663LL) ^
                                  static_cast<unsigned long long>(surface * 83492791LL)) %
                                 kCells);
    const double fa = sa - static_cast<double>(ia);
    const double fb = sb - static_cast<double>(ib);
    const bool frame = fa < 0.08 || fb < 0.08;
    return frame ? 45.0 : cells_[hash];
  }

  [[nodiscard]] double shade(double x0, double y0, double z0, double dx, double dy,
                             double dz) const {
    double t_best = 1e30;
    int surface = -1;
    auto consider = [&](double t, int s) {
      if (t > 1e-9 && t < t_best) {
        t_best = t;
        surface = s;
      }
    };
    if (dy > 1e-12) {
      consider((kHalfWidth - y0) / dy, 0);
    }
    if (dy < -1e-12) {
      consider((-kHalfWidth - y0) / dy, 1);
    }
    if (dz > 1e-12) {
      consider((kHeight - z0) / dz, 2);
    }
    if (dz < -1e-12) {
      consider((0.0 - z0) / dz, 3);
    }
    if (dx > 1e-12) {
      consider((kEnd - x0) / dx, 4);
    }
    if (surface < 0) {
      return 80.0;
    }
    const double hx = x0 + t_best * dx;
    const double hy = y0 + t_best * dy;
    const double hz = z0 + t_best * dz;
    switch (surface) {
      case 0:
      case 1:
        return texture(hx, hz, surface);
      case 2:
      case 3:
        return texture(hx, hy, surface);
      default:
        return texture(hy, hz, surface);
    }
  }

  std::vector<double> cells_ = std::vector<double>(kCells);
};

/// \brief A random image: blocks, gradients and noise (looks like camera frames to Otsu).
inline cv::Mat randomImage(std::mt19937& rng, int width, int height) {
  cv::Mat image(height, width, CV_8UC1);
  std::uniform_int_distribution<int> level(0, 255);
  std::uniform_int_distribution<int> kind(0, 2);
  switch (kind(rng)) {
    case 0:  // uniform noise
      cv::randu(image, 0, 256);
      break;
    case 1: {  // blocks
      const int block = 1 + level(rng) % 16;
      const auto salt = static_cast<std::uint32_t>(rng());
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          std::uint32_t h = static_cast<std::uint32_t>((y / block) * 7919 + (x / block)) ^ salt;
          h ^= h >> 16;
          h *= 0x45d9f3bU;
          h ^= h >> 16;
          image.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(h & 0xFF);
        }
      }
      break;
    }
    default: {  // smooth gradient + sparse bright spots
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          image.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x * 3 + y) % 256 / 2);
        }
      }
      for (int i = 0; i < width * height / 20; ++i) {
        image.at<std::uint8_t>(level(rng) % height, level(rng) % width) =
            static_cast<std::uint8_t>(level(rng));
      }
    }
  }
  return image;
}

}  // namespace divsnav::eval
