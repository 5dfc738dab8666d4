#pragma once

// A replay's inputs recorded as the stream of messages the daemon's threads would carry, and
// the lockstep run of the estimation and driving stages over it.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "divsnav/msg/messages.h"
#include "divsnav/nav/driving_stage.h"
#include "divsnav/nav/estimation_stage.h"
#include "replay_fixture.h"

namespace divsnav::nav::test {

/// One input of the recorded stream: a camera frame (pixels in StageStream::pixels) or the
/// odometry a command is computed from.
struct StageEvent {
  bool frame = false;
  std::size_t pixel_offset = 0;  // frames: start of its pixels in StageStream::pixels
  msg::Odometry odometry;        // at the frame's capture time, or of the command tick
};

struct StageStream {
  std::vector<StageEvent> events;
  std::vector<std::uint8_t> pixels;

  [[nodiscard]] FrameInput frameInput(const StageEvent& event) const {
    return makeFrameInput(
        core::ImageView{pixels.data() + event.pixel_offset, SyntheticSequence::kWidth,
                        SyntheticSequence::kHeight, SyntheticSequence::kWidth},
        event.odometry.timestamp_ns, event.odometry);
  }
};

/// The two stages of one replay, configured and started on \a route.
struct Stages {
  EstimationStage estimation;
  DrivingStage driving;

  ::testing::AssertionResult start(const core::DivsParams& divs, const NavParams& nav,
                                   const Route& route) {
    if (auto e = estimation.configure(divs, nav, SyntheticSequence::kWidth,
                                      SyntheticSequence::kHeight)) {
      return ::testing::AssertionFailure() << *e;
    }
    if (auto e = driving.configure(divs, nav)) {
      return ::testing::AssertionFailure() << *e;
    }
    if (!estimation.start(&route, msg::Odometry{})) {
      return ::testing::AssertionFailure() << estimation.startRefusal();
    }
    driving.start(&route, msg::Odometry{}, estimation.groundSteers());
    return ::testing::AssertionSuccess();
  }
};

/// Closes the loop in lockstep (a unicycle, synthetic frames every 2 cm moved by \a shift_px),
/// exactly as ReplayDriver does, for up to \a ticks command ticks or the route's end. When
/// given, records the stream into \a stream and the commands into \a commands (the only
/// allocations: none when both are null and \a sequence has made a frame before).
/// \return the drift estimates that came out.
inline int runLockstep(Stages& stages, SyntheticSequence& sequence, int shift_px, int ticks,
                       StageStream* stream, std::vector<msg::VelocityCommand>* commands) {
  msg::Odometry odometry{};
  double next_frame_m = 0.0;
  int estimates = 0;
  for (int i = 0; i < ticks && stages.driving.state() != DrivingState::kFinished; ++i) {
    if (stream != nullptr) {
      stream->events.push_back(StageEvent{false, 0, odometry});
    }
    const msg::VelocityCommand command = stages.driving.step(odometry, odometry.timestamp_ns);
    if (commands != nullptr) {
      commands->push_back(command);
    }
    integrateUnicycle(odometry, command.twist);
    if (odometry.distance_m < next_frame_m) {
      continue;
    }
    next_frame_m += kFrameSpacing_m;
    const int k = static_cast<int>(std::lround(odometry.distance_m / kFrameSpacing_m));
    const FrameInput input =
        makeFrameInput(sequence.frame(k, shift_px), odometry.timestamp_ns, odometry);
    if (stream != nullptr) {
      StageEvent event{true, stream->pixels.size(), odometry};
      stream->pixels.insert(
          stream->pixels.end(), input.image.data,
          input.image.data + static_cast<std::ptrdiff_t>(input.image.width) * input.image.height);
      stream->events.push_back(event);
    }
    stages.estimation.step(stages.driving.feedback());
    const msg::DriftEstimate estimate = stages.estimation.step(input, odometry.timestamp_ns);
    estimates +=
        estimate.status == msg::EstimateStatus::kEstimate && estimate.use == msg::FrameUse::kPushed
            ? 1
            : 0;
    (void)stages.driving.step(estimate, odometry.timestamp_ns);
  }
  return estimates;
}

/// runLockstep() recording the stream. \return the commands, one per tick.
inline std::vector<msg::VelocityCommand> recordLockstep(Stages& stages, int shift_px, int ticks,
                                                        StageStream& stream) {
  SyntheticSequence sequence;
  std::vector<msg::VelocityCommand> commands;
  (void)runLockstep(stages, sequence, shift_px, ticks, &stream, &commands);
  return commands;
}

/// Bitwise equality of two commands (timestamps, both doubles, source).
inline bool sameBits(const msg::VelocityCommand& a, const msg::VelocityCommand& b) {
  return a.timestamp_ns == b.timestamp_ns && a.source == b.source &&
         std::memcmp(&a.twist.linear_mps, &b.twist.linear_mps, sizeof(double)) == 0 &&
         std::memcmp(&a.twist.angular_radps, &b.twist.angular_radps, sizeof(double)) == 0;
}

}  // namespace divsnav::nav::test
