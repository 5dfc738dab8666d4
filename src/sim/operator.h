#pragma once

// Private to the simulator (src/sim): the simulated teach operator, shared by the lockstep
// closed loop (closed_loop.cpp) and the live robot (live_robot.cpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "divsnav/core/units.h"
#include "divsnav/msg/geometry.h"
#include "divsnav/msg/messages.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/sim/scenario.h"

namespace divsnav::sim {

/// \brief The teach operator: an in-place turn (optional), then pure pursuit along the route
/// (expressed relative to the robot's start pose) at the teach speed, then a stop.
///
/// The constructor allocates (the route polyline); restart() and command() do not (real-time
/// safe). One thread.
class Operator {
 public:
  Operator(const Scenario& s, const msg::Pose2& start)
      : speed_mps_(s.teach_speed_mps),
        turn_rad_(s.teach_initial_turn_deg * core::kRadPerDeg),
        local_(routePolyline(s.route, 0.02)),
        path_(local_.size()),
        arc_(local_.size(), 0.0) {
    restart(start);
  }

  /// \brief Starts over from \a start: the route laid out from there, the turn still to do.
  /// No allocation.
  void restart(const msg::Pose2& start) {
    for (std::size_t i = 0; i < local_.size(); ++i) {
      path_[i] = nav::compose(start, local_[i]);
    }
    arc_[0] = 0.0;
    for (std::size_t i = 1; i < path_.size(); ++i) {
      arc_[i] = arc_[i - 1] +
                std::hypot(path_[i].x_m - path_[i - 1].x_m, path_[i].y_m - path_[i - 1].y_m);
    }
    length_m_ = arc_.back();
    turn_target_rad_ = nav::wrapAngle(start.theta_rad + turn_rad_);
    turning_ = turn_rad_ != 0.0;
    done_ = false;
    index_ = 0;
  }

  /// Rotates the route about the start by the initial turn once the turn is done.
  msg::Twist command(const msg::Pose2& pose) {
    if (turning_) {
      const double error = nav::wrapAngle(turn_target_rad_ - pose.theta_rad);
      if (std::abs(error) < 0.05 * core::kRadPerDeg) {
        turning_ = false;
        rotate(pose);
      } else {
        return msg::Twist{0.0, std::clamp(2.0 * error, -0.4, 0.4)};
      }
    }
    // Nearest point, searched forward from the last one.
    while (index_ + 1 < path_.size() &&
           dist2(path_[index_ + 1], pose) <= dist2(path_[index_], pose)) {
      ++index_;
    }
    const double along = arc_[index_];
    if (along >= length_m_ - 1e-3 || done_) {
      done_ = true;
      return {};
    }
    const double remaining = length_m_ - along;
    // Target point one lookahead ahead (beyond the end: along the last heading).
    const double target_arc = along + kLookahead_m;
    msg::Pose2 target;
    if (target_arc >= length_m_) {
      const msg::Pose2& last = path_.back();
      const double extra = target_arc - length_m_;
      target = msg::Pose2{last.x_m + extra * std::cos(last.theta_rad),
                          last.y_m + extra * std::sin(last.theta_rad), 0.0};
    } else {
      std::size_t j = index_;
      while (j + 1 < path_.size() && arc_[j] < target_arc) {
        ++j;
      }
      target = path_[j];
    }
    const msg::Pose2 local = nav::relative(pose, target);
    const double l2 = local.x_m * local.x_m + local.y_m * local.y_m;
    const double curvature = l2 > 1e-9 ? 2.0 * local.y_m / l2 : 0.0;
    // Slow down over the last 10 cm so the stop lands on the end.
    const double v = std::min(speed_mps_, std::max(0.05, remaining * 3.0));
    return msg::Twist{v, v * curvature};
  }
  [[nodiscard]] bool done() const { return done_; }
  [[nodiscard]] double length_m() const { return length_m_; }

 private:
  static constexpr double kLookahead_m = 0.4;
  static double dist2(const msg::Pose2& a, const msg::Pose2& b) {
    return (a.x_m - b.x_m) * (a.x_m - b.x_m) + (a.y_m - b.y_m) * (a.y_m - b.y_m);
  }
  void rotate(const msg::Pose2& pose) {
    const msg::Pose2 start = path_.front();
    for (msg::Pose2& p : path_) {
      p = nav::compose(pose, nav::relative(start, p));
    }
  }

  double speed_mps_;
  double turn_rad_;
  double turn_target_rad_ = 0.0;
  bool turning_ = false;
  bool done_ = false;
  std::vector<msg::Pose2> local_;  ///< the route polyline from the origin
  std::vector<msg::Pose2> path_;   ///< the route laid out from the start pose
  std::vector<double> arc_;
  double length_m_ = 0.0;
  std::size_t index_ = 0;
};

}  // namespace divsnav::sim
