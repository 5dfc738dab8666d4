#pragma once

// Shared helpers of the world/renderer tests: temp folders and image statistics.

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "divsnav/sim/renderer.h"

namespace divsnav::sim::testing {

/// A fresh temporary folder, removed with its contents on destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "divsnav_world_XXXXXX").string();
    if (mkdtemp(tmpl.data()) != nullptr) {
      path_ = tmpl;
    }
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) {
      std::filesystem::remove_all(path_, ec);
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

inline WorldConfig straightRoute(WorldPreset preset, std::uint64_t seed, double length_m = 10.0) {
  WorldConfig c;
  c.preset = preset;
  c.seed = seed;
  c.route = {{0.0, 0.0, 0.0}, {length_m, 0.0, 0.0}};
  return c;
}

/// Renders one frame; empty vector on failure.
inline std::vector<std::uint8_t> renderOnce(const World& world, const CameraModel& cam,
                                            const Conditions& cond, const msg::Pose2& pose,
                                            double t_s) {
  Renderer r;
  std::string error;
  if (!r.configure(world, cam, cond, &error)) {
    return {};
  }
  std::vector<std::uint8_t> img(static_cast<std::size_t>(cam.width) *
                                static_cast<std::size_t>(cam.height));
  if (!r.render(pose, t_s, img)) {
    return {};
  }
  return img;
}

inline double mean(const std::vector<std::uint8_t>& img) {
  double s = 0;
  for (auto p : img) {
    s += p;
  }
  return s / static_cast<double>(img.size());
}

inline double meanAbsDiff(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    s += std::abs(int{a[i]} - int{b[i]});
  }
  return s / static_cast<double>(a.size());
}

inline std::size_t countDifferent(const std::vector<std::uint8_t>& a,
                                  const std::vector<std::uint8_t>& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    n += a[i] != b[i] ? 1 : 0;
  }
  return n;
}

}  // namespace divsnav::sim::testing
