#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "daemon_channels.h"
#include "divsnav/core/params.h"
#include "divsnav/hardware/clock.h"
#include "divsnav/log/flight_record.h"
#include "divsnav/nav/estimation_stage.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/odometry_history.h"
#include "divsnav/nav/route.h"
#include "divsnav/nav/start_view.h"
#include "divsnav/nav/teach_recorder.h"

namespace divsnav::daemon {

/// \brief Where the teach's selected frames go (the recorder thread's ring). Implementations
/// are real-time safe: they hand over, they never write.
class TeachSink {
 public:
  virtual ~TeachSink() = default;
  TeachSink() = default;
  TeachSink(const TeachSink&) = delete;
  TeachSink& operator=(const TeachSink&) = delete;
  TeachSink(TeachSink&&) = delete;
  TeachSink& operator=(TeachSink&&) = delete;
  virtual void begin(const RouteName& name, std::int64_t now_ns) = 0;
  /// \brief The start view of the teach begun last (its first camera frame), before its first
  /// frame(). Default: dropped.
  virtual void startView(const nav::StartView& view) { (void)view; }
  /// \brief Profile entry \a profile_index of \a route was just recorded (with its vector, if
  /// any).
  virtual void frame(const nav::Route& route, std::size_t profile_index) = 0;
  virtual void end(bool complete, std::int64_t now_ns) = 0;
};

/// \brief The camera frames of the frame pool, allocated once.
struct FramePool {
  int width = 0;
  int height = 0;
  std::array<std::vector<std::uint8_t>, kFramePoolSize> pixels;
  void allocate(int w, int h) {
    width = w;
    height = h;
    for (auto& p : pixels) {
      p.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
    }
  }
};

/// \brief The estimation thread: takes pooled camera frames with the odometry at their capture
/// time and runs the teach recorder (teaching) or the estimation stage (replaying) on them;
/// estimates go to the command loop, selected teach frames to the TeachSink.
///
/// configure() allocates (recorder capacity, stage buffers, odometry history); run() is
/// real-time safe. One thread calls run().
class EstimationWorker {
 public:
  EstimationWorker(Channels& channels, hw::Clock& clock, FramePool& pool,
                   const std::array<const nav::Route*, 2>& routes, TeachSink& sink);
  EstimationWorker(const EstimationWorker&) = delete;
  EstimationWorker& operator=(const EstimationWorker&) = delete;
  ~EstimationWorker() = default;
  EstimationWorker(EstimationWorker&&) = delete;
  EstimationWorker& operator=(EstimationWorker&&) = delete;

  /// \param[in] max_frames route capacity in selected frames
  [[nodiscard]] std::optional<std::string> configure(const core::DivsParams& divs,
                                                     const nav::NavParams& nav,
                                                     std::size_t max_frames,
                                                     std::int64_t odometry_max_hold_ns);
  /// \brief Where the estimation stage runs its image and floor pieces (see
  /// nav::ParallelRunner); nullptr: both on this thread. Before run().
  void setParallelRunner(nav::ParallelRunner* runner) { estimation_.setParallelRunner(runner); }
  /// \brief Where the flight recorder's records of this thread go (estimates, vectors,
  /// thumbnails and change images, as \a queue's FrameLogging says); nullptr: none. The
  /// change images keep every \a change_image_step-th pixel (0: none). After configure(),
  /// before run() (allocates).
  void setFlightLog(log::FlightRecordQueue* queue, int change_image_step);
  /// \brief Makes start views (nav::StartView) of a camera of field of view \a hfov_deg: the
  /// teach's first frame's for the TeachSink, and while idle every frame's for
  /// Channels::current_view. 0 (the default): none. Before run().
  void setStartViews(double hfov_deg) { start_view_hfov_deg_ = hfov_deg; }
  void run();

  /// \brief Frames given up because the odometry at their capture time was unknown.
  [[nodiscard]] std::uint64_t framesWithoutOdometry() const { return frames_without_odometry_; }

 private:
  void handle(const EstimationCommand& command, std::int64_t now_ns);
  void process(const PooledFrame& frame, std::int64_t now_ns);
  // The flight recorder's records of a teach frame or a replay estimate (real-time safe).
  void logTeachFrame(const nav::FrameInput& input, nav::TeachFrameResult result);
  void logEstimate(const nav::FrameInput& input, const msg::DriftEstimate& estimate);

  Channels& channels_;
  hw::Clock& clock_;
  FramePool& pool_;
  std::array<const nav::Route*, 2> routes_;
  TeachSink& sink_;
  nav::TeachRecorder recorder_;
  nav::EstimationStage estimation_;
  nav::OdometryHistory history_;
  bool teaching_ = false;
  bool replaying_ = false;
  std::uint64_t operator_version_ = 0;
  std::uint64_t feedback_version_ = 0;
  std::uint64_t frames_without_odometry_ = 0;
  log::FlightRecordQueue* log_ = nullptr;
  double start_view_hfov_deg_ = 0.0;
  bool want_start_view_ = false;  // teaching: the next frame's start view goes to the sink
  nav::StartView view_;           // scratch, 3 KB (not on the stack)
};

}  // namespace divsnav::daemon
