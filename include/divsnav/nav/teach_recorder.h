#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "divsnav/core/divs_stream.h"
#include "divsnav/core/frame_selector.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/core/image_view.h"
#include "divsnav/core/params.h"
#include "divsnav/msg/messages.h"
#include "divsnav/nav/frame_input.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/nav/route.h"

namespace divsnav::nav {

/// \brief Outcome of offering one camera frame to the teach recorder.
enum class TeachFrameResult {
  kSkipped,     ///< not selected (too little distance since the last selected frame, or
                ///< captured before start())
  kProfile,     ///< selected; profile entry recorded, no change vector yet (stream filling
                ///< or paused in a turn)
  kVector,      ///< selected; profile entry and change vector recorded
  kRouteFull,   ///< selected but the route's capacity is used up; nothing recorded
  kNotStarted,  ///< start() has not been called
  kRefused,     ///< the frame has no pixels or not the configured size; nothing recorded
};

/// \brief Records a taught route from camera frames, odometry and the operator's commands.
///
/// Every camera frame is offered with the odometry at its capture time and the operator's
/// current velocity command. Frames are selected every q metres of travel (core::FrameSelector);
/// each selected frame adds a profile entry and feeds the DiVS stream; once the stream holds w
/// binary images its change vector is recorded too. While the taught turn rate (commanded or
/// measured between selected frames) exceeds NavParams::pause_turn_rate_radps the stream is
/// reset (a time zero), so no change vector mixes a turn into it — the replay pauses there too.
///
/// With NavParams::ground enabled (ground bins > 0) each vector entry also keeps the ground
/// vector of the same frame (core::GroundProfile, the teach camera's heading as reference).
///
/// Times, distances and poses are stored relative to the start() sample; the route records the
/// parameters and frame size it was taught with (RouteParams). A frame of another size than
/// the configured one is refused and counted (refusedFrames()), never recorded.
///
/// As a pipeline stage it takes frame messages (step(FrameInput)) and the operator's command
/// messages (step(msg::VelocityCommand)), the latest of which goes with each frame.
///
/// State machine: unconfigured →configure()→ idle →start()→ recording →start()→ recording a
/// new route. configure() and takeRoute() allocate; start(), offer() and step() are real-time
/// safe.
/// Not thread-safe.
class TeachRecorder {
 public:
  TeachRecorder() = default;
  TeachRecorder(const TeachRecorder&) = delete;
  TeachRecorder& operator=(const TeachRecorder&) = delete;
  TeachRecorder(TeachRecorder&&) = delete;
  TeachRecorder& operator=(TeachRecorder&&) = delete;
  ~TeachRecorder() = default;

  /// \brief Prepares for \a width × \a height frames and routes of up to \a max_frames
  /// selected frames. \return std::nullopt on success, otherwise why not.
  [[nodiscard]] std::optional<std::string> configure(const core::DivsParams& divs,
                                                     const NavParams& nav, int width, int height,
                                                     std::size_t max_frames);

  /// \brief Begins a new route at \a origin (its pose becomes the route's origin).
  void start(const msg::Odometry& origin);

  /// \brief Offers one camera frame. \param[in] odometry at the frame's capture time.
  /// \param[in] command the operator's velocity command at that time.
  TeachFrameResult offer(const core::ImageView& frame, const msg::Odometry& odometry,
                         const msg::Twist& command);

  /// \brief Stage form of offer(): takes the operator's latest velocity command (another
  /// commander on the bus), used with the frames that follow. Real-time safe.
  void step(const msg::VelocityCommand& operator_command) { operator_command_ = operator_command; }
  /// \brief Stage form of offer(): offers \a frame with the operator's latest command.
  /// Real-time safe.
  TeachFrameResult step(const FrameInput& frame, std::int64_t now_ns);

  [[nodiscard]] const Route& route() const { return route_; }
  /// \brief Hands the recorded route over and allocates its successor, so the next start()
  /// does not allocate. The recorder must be start()ed again. Not real-time safe.
  [[nodiscard]] Route takeRoute();
  /// \brief Frames offer() refused (see TeachFrameResult::kRefused) since configure().
  [[nodiscard]] std::uint64_t refusedFrames() const { return refused_frames_; }
  /// \brief The teach stream (for logs and plots).
  [[nodiscard]] const core::DivsStream& stream() const { return stream_; }
  /// \brief core::DivsStream::sampleChangeImage() on the stream, for the flight log (after
  /// configure(), which turns it off; allocates).
  void sampleChangeImage(int step) { stream_.sampleChangeImage(step); }
  [[nodiscard]] bool recording() const { return recording_; }

 private:
  core::DivsParams divs_;
  NavParams nav_;
  std::size_t max_frames_ = 0;
  RouteParams route_params_;
  std::uint64_t refused_frames_ = 0;
  bool configured_ = false;
  bool recording_ = false;
  core::DivsStream stream_;
  core::GroundProfile ground_;
  core::FrameSelector selector_;
  Route route_;
  msg::Odometry origin_;
  msg::VelocityCommand operator_command_;
  bool have_last_selected_ = false;
  msg::Odometry last_selected_;
};

}  // namespace divsnav::nav
