#pragma once

// Private to the simulator (src/sim): shared by the lockstep closed loop (closed_loop.cpp) and
// the live robot (live_robot.cpp), so both measure ground truth the same way.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "divsnav/msg/geometry.h"

namespace divsnav::sim {

/// \brief Projects poses onto a polyline with arc lengths: signed lateral distance (+ left), arc
/// position and the polyline heading there.
///
/// Borrows both vectors (they must outlive the projector; they may grow between calls). A
/// polyline of fewer than two points gives a default Projection. Real-time safe (no
/// allocation); O(points) per call.
class PathProjector {
 public:
  PathProjector(const std::vector<msg::Pose2>& path, const std::vector<double>& arc)
      : path_(path), arc_(arc) {}

  struct Projection {
    double along_m = 0.0;
    double lateral_m = 0.0;
    msg::Pose2 on_path;
  };

  [[nodiscard]] Projection project(const msg::Pose2& p) const {
    Projection best;
    double best_d2 = std::numeric_limits<double>::infinity();
    const std::size_t n = path_.size();
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double ax = path_[i].x_m, ay = path_[i].y_m;
      const double dx = path_[i + 1].x_m - ax, dy = path_[i + 1].y_m - ay;
      const double len2 = dx * dx + dy * dy;
      if (len2 <= 1e-12) {
        continue;
      }
      double u = ((p.x_m - ax) * dx + (p.y_m - ay) * dy) / len2;
      // The first and last segments extend beyond the ends.
      if (i > 0) {
        u = std::max(u, 0.0);
      }
      if (i + 2 < n) {
        u = std::min(u, 1.0);
      }
      const double qx = ax + u * dx, qy = ay + u * dy;
      const double d2 = (p.x_m - qx) * (p.x_m - qx) + (p.y_m - qy) * (p.y_m - qy);
      if (d2 < best_d2) {
        best_d2 = d2;
        const double len = std::sqrt(len2);
        best.along_m = arc_[i] + u * len;
        best.lateral_m = (dx * (p.y_m - ay) - dy * (p.x_m - ax)) / len;
        best.on_path = msg::Pose2{qx, qy, std::atan2(dy, dx)};
      }
    }
    return best;
  }

 private:
  const std::vector<msg::Pose2>& path_;
  const std::vector<double>& arc_;
};

}  // namespace divsnav::sim
