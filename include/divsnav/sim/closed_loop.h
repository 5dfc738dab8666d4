#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "divsnav/log/flight_log.h"
#include "divsnav/msg/messages.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/nav/replay_controller.h"
#include "divsnav/nav/route.h"
#include "divsnav/sim/scenario.h"
#include "divsnav/sim/world.h"

namespace divsnav::sim {

/// \brief One control tick of a traversal, as written to path.csv.
struct PathRow {
  double t_s = 0.0;              ///< time since the traversal start, seconds
  msg::Pose2 teach;              ///< teach true pose nearest to the robot (replay only)
  msg::Pose2 truth;              ///< true pose, world frame
  msg::Pose2 odometry;           ///< odometry pose mapped into the world at the teach start
  double distance_m = 0.0;       ///< odometry distance since the start
  int shift_columns = 0;         ///< last selected shift (replay)
  double delta_theta_deg = 0.0;  ///< last Δθ estimate (replay)
  double delta_y_m = 0.0;        ///< last Δy estimate (replay)
  double confidence = 0.0;       ///< confidence of the last estimate (replay)
  msg::Twist command;            ///< command sent this tick
  nav::ReplayState state = nav::ReplayState::kIdle;
  double lateral_error_m = 0.0;    ///< signed distance to the teach path, + = left (replay)
  double heading_error_deg = 0.0;  ///< heading minus the teach heading there (replay)
};

/// \brief One drift estimate of a replay (or of an offline comparison): the Fig. 5/8 data.
struct EstimateRow {
  double t_s = 0.0;                  ///< simulated time of the frame, seconds
  msg::DriftEstimate estimate;       ///< the estimation stage's message for the frame
  bool maneuver = false;             ///< paper mode: the estimate started a manoeuvre
  double heading_target_deg = 0.0;   ///< continuous mode's heading target after the estimate
  msg::DriftFilterState filter;      ///< continuous mode's drift filter after the estimate
  double true_lateral_m = 0.0;       ///< ground truth at the frame: lateral error, + = left
  double true_heading_deg = 0.0;     ///< ground truth at the frame: heading error, + = left
  std::vector<double> shift_vector;  ///< S, 2d−1 values, index s + d − 1
};

/// \brief Options of a traversal beyond the scenario.
struct TraversalOptions {
  std::string save_frames_dir;  ///< non-empty: write selected frames + odometry.csv here
  bool keep_shift_vectors = true;
  /// Non-null: the traversal's flight log goes into this open file, as divsd's would (mode
  /// changes, odometry, commands, set-points, estimates, vectors, thumbnails) plus the ground
  /// truth; times shifted by log_time_offset_ns (a replay after its teach in one log).
  log::FlightLogFile* flight_log = nullptr;
  std::int64_t log_time_offset_ns = 0;
  int thumbnail_step = 4;      ///< thumbnails keep every n-th pixel of every n-th row
  int change_image_step = 4;   ///< change images keep every n-th pixel of every n-th row
  int change_image_every = 5;  ///< a change image with every n-th selected frame (0: none)
};

/// \brief What a teach leaves behind.
struct TeachResult {
  nav::Route route;
  std::vector<PathRow> rows;          ///< per control tick
  std::vector<msg::Pose2> true_path;  ///< true poses, per control tick, while moving
  std::vector<double> true_arc_m;     ///< arc length of true_path
  msg::Pose2 start_pose;              ///< true start pose (after the initial turn, if any)
  double duration_s = 0.0;
  std::size_t frames = 0;  ///< camera frames rendered
  std::size_t selected_frames = 0;
  std::int64_t end_time_ns = 0;  ///< simulated time at its end (the next log's offset)
};

/// \brief What a replay leaves behind.
struct ReplayResult {
  bool completed = false;  ///< the route's end was reached before the timeout
  std::vector<PathRow> rows;
  std::vector<EstimateRow> estimates;
  double duration_s = 0.0;
  std::size_t frames = 0;
  int maneuvers = 0;
  double low_confidence_at_m = -1.0;  ///< distance where low_confidence first rose; −1: never
};

/// \brief Final and overall errors of a replay against its teach (true poses).
struct RunMetrics {
  bool completed = false;
  double route_length_m = 0.0;         ///< true length of the teach path
  double final_lateral_error_m = 0.0;  ///< + = left of the teach path
  double final_heading_error_deg = 0.0;
  double max_lateral_error_m = 0.0;  ///< max |lateral| over the replay
  double mean_abs_lateral_error_m = 0.0;
  double final_along_track_error_m = 0.0;  ///< + = stopped beyond the teach end
  double final_position_error_m = 0.0;     ///< distance between the two end points
  double initial_lateral_error_m = 0.0;    ///< lateral error at the replay start
  int maneuvers = 0;
  int estimates = 0;
};

/// \brief Teach (an operator drives the route) and replay (nav::ReplayController drives it) in
/// the simulated world, closing the loop through the sim camera, the sim CAN bus, the firmware
/// model and the physics. Deterministic: same scenario → same bytes. Allocates; a tool, not
/// the real-time path (the navigation library it drives is real-time safe itself).
class ClosedLoop {
 public:
  /// \brief Generates the world of \a scenario. \param[out] error one line on failure.
  [[nodiscard]] static std::optional<World> makeWorld(const Scenario& scenario, std::string* error);
  /// \brief Drives the teach. \param[out] error one line on failure.
  [[nodiscard]] static std::optional<TeachResult> teach(const Scenario& scenario,
                                                        const World& world,
                                                        const TraversalOptions& options,
                                                        std::string* error);
  /// \brief Replays \a teach. \param[out] error one line on failure.
  [[nodiscard]] static std::optional<ReplayResult> replay(const Scenario& scenario,
                                                          const World& world,
                                                          const TeachResult& teach,
                                                          const TraversalOptions& options,
                                                          std::string* error);
  /// \brief Offline comparison (Fig. 8): drives a teach of \a other (e.g. with an initial turn)
  /// and estimates, frame by frame, its shift against \a reference's route with the core.
  [[nodiscard]] static std::optional<std::vector<EstimateRow>> compare(
      const Scenario& other, const World& world, const TeachResult& reference,
      const TraversalOptions& options, std::string* error);
  /// \brief Errors of \a replay against \a teach.
  [[nodiscard]] static RunMetrics metrics(const TeachResult& teach, const ReplayResult& replay);
};

}  // namespace divsnav::sim
