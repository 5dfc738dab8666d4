#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "daemon_messages.h"
#include "divsnav/daemon/route_store.h"
#include "divsnav/nav/route.h"
#include "divsnav/nav/start_view.h"
#include "divsnav/pipeline/latest_slot.h"
#include "divsnav/pipeline/spsc_ring.h"
#include "doorbell.h"
#include "estimation_worker.h"

namespace divsnav::daemon {

/// \brief One item from the estimation thread to the recorder thread.
struct RecorderItem {
  enum class Kind : std::uint8_t { kBegin, kFrame, kEnd };
  Kind kind = Kind::kFrame;
  RouteName name{};                ///< kBegin
  std::uint64_t teach = 0;         ///< kBegin: the teach's number (pairs it with its start view)
  bool complete = true;            ///< kEnd: false when interrupted
  std::int64_t time_ns = 0;        ///< kBegin, kEnd: the daemon clock
  nav::RouteFrameRecord record{};  ///< kFrame
};

/// \brief A teach's start view, estimation thread → recorder thread (3 KB: not through the ring).
struct NumberedStartView {
  std::uint64_t teach = 0;  ///< RecorderItem::teach of the teach it belongs to
  nav::StartView view;
};

/// \brief The outcome of the last teach, as the control thread reports it.
struct TeachOutcome {
  std::uint64_t sequence = 0;  ///< teaches ended since the start
  std::string name;
  bool saved = false;
  bool complete = false;
  double length_m = 0.0;
  std::size_t frames = 0;
  std::string error;  ///< why it could not be saved
};

/// \brief The recorder thread's route side (all its disk I/O): takes a teach's selected frames
/// from the estimation thread through a lock-free ring and writes the route with checkpoints
/// every \a checkpoint_m metres (RouteCheckpointWriter: temp file, fsync, rename, fsync the
/// directory), so an interrupted teach is kept up to its last checkpoint.
///
/// The TeachSink side (begin/frame/end) runs on the estimation thread: real-time safe (a ring
/// push each). run() runs on the recorder thread; outcome() on any thread.
class RouteRecorder final : public TeachSink {
 public:
  /// \param[in] params what the daemon's teaches are recorded with (camera size included)
  RouteRecorder(RouteStore& store, const nav::RouteParams& params, double camera_hfov_deg,
                double checkpoint_m, std::size_t max_frames);

  // TeachSink (estimation thread).
  void begin(const RouteName& name, std::int64_t now_ns) override;
  void startView(const nav::StartView& view) override;
  void frame(const nav::Route& route, std::size_t profile_index) override;
  void end(bool complete, std::int64_t now_ns) override;

  /// \brief Writes until \a stop (and the ring is drained). Recorder thread.
  void run(const std::atomic<bool>& stop);
  /// \brief The last teach's outcome (copy). Thread-safe.
  [[nodiscard]] TeachOutcome outcome() const;
  /// \brief Items the ring could not take (the recorder fell behind): a teach with lost frames
  /// is saved as incomplete.
  [[nodiscard]] std::uint64_t lost() const { return lost_.load(std::memory_order_relaxed); }
  /// \brief Bumped once per turn of run() (the service watchdog's view of the recorder thread).
  [[nodiscard]] const std::atomic<std::uint64_t>& heartbeat() const { return heartbeat_; }

 private:
  void push(const RecorderItem& item);
  void handle(const RecorderItem& item);
  // Gives the current teach its start view once the estimation thread has published it.
  void takeStartView();

  nav::RouteParams params_;
  RouteMeta meta_template_;
  RouteCheckpointWriter writer_;
  pipeline::SpscRing<RecorderItem, 2048> ring_;
  pipeline::LatestSlot<NumberedStartView> start_view_;
  std::uint64_t begun_ = 0;       // estimation thread: teaches begun
  std::uint64_t teach_ = 0;       // recorder thread: the teach being written
  bool have_start_view_ = false;  // recorder thread: the current teach has its start view
  NumberedStartView taken_;       // recorder thread: scratch
  Doorbell bell_;
  std::atomic<std::uint64_t> lost_{0};
  std::atomic<std::uint64_t> heartbeat_{0};
  std::uint64_t lost_at_begin_ = 0;
  bool writing_ = false;
  std::string name_;
  std::string begin_error_;           // why the current teach's file could not be begun
  mutable std::mutex outcome_mutex_;  // recorder ↔ control thread only, never real-time
  TeachOutcome outcome_;
};

}  // namespace divsnav::daemon
