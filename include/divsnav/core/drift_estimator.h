#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/column_remap.h"
#include "divsnav/core/control_law.h"
#include "divsnav/core/correspondence.h"
#include "divsnav/core/divs_stream.h"
#include "divsnav/core/shift_estimator.h"
#include "divsnav/core/shift_selector.h"

namespace divsnav::core {

/// \brief A taught route as the estimator reads it: positions and change vectors, either as
/// floats (tools, tests) or as the codes a stored route keeps (change_vector_codec.h).
struct TeachRoute {
  TeachTrack track;                      ///< one entry per teach change vector
  std::span<const ChangeValue> vectors;  ///< size() × bins values, row-major (or empty)
  int bins = 0;                          ///< d of the vectors
  std::span<const std::uint16_t> codes;  ///< size() × bins codes, when vectors is empty
  std::span<const float> scales;         ///< one scale per coded vector
  [[nodiscard]] std::size_t size() const { return track.size(); }
  /// \brief Vector \a i: a view of the floats, or decoded into \a scratch (bins values).
  [[nodiscard]] std::span<const ChangeValue> vector(std::size_t i,
                                                    std::span<ChangeValue> scratch) const;
};

/// \brief What one replay step produced.
enum class DriftStatus {
  kRefused,     ///< the frame could not be used (no pixels, wrong size): nothing changed
  kFilling,     ///< the replay stream is still filling after a time zero: no shift vector yet
  kNoEstimate,  ///< a shift vector, but a flat one (ShiftSelector), or the frame repeated the
                ///< previous one exactly (DivsStream::lastDifferenceEmpty()): no estimate
  kEstimate,    ///< a shift estimate and its drift
};

/// \brief The result of one replay step.
struct DriftResult {
  DriftStatus status = DriftStatus::kFilling;
  std::size_t teach_index = 0;  ///< corresponding teach change vector (not when refused)
  ShiftEstimate shift;          ///< selected shift and confidence (when an estimate)
  DriftEstimate drift;          ///< Δθ, Δy from the clipped law (when an estimate)
  /// \brief True when the step produced an estimate.
  [[nodiscard]] bool valid() const { return status == DriftStatus::kEstimate; }
};

/// \brief One replay step of the method: update the replay stream with a selected frame,
/// pair it with a teach change vector, estimate and select the shift, apply the control law.
///
/// Composes DivsStream, Correspondence, ShiftEstimator, ShiftSelector and driftFromShift()
/// exactly as the paper chains them. With visual correspondence the teach vector is chosen
/// within ±visual_window vectors of the position the travelled distance expects (eq. 13),
/// never behind the last match, as the one whose shift vector peaks highest against the replay
/// vector; it costs one WINC per candidate (each teach vector's windows are normalised once,
/// while it stays a candidate). Without odometry, callers pass the frame count as
/// distance on both steps. timeZero() resets the stream, selector and (optionally)
/// nothing else: the correspondence clamp survives a time zero because the robot does not
/// move backwards along the route.
///
/// configure() allocates; step() and timeZero() are real-time safe. Not thread-safe.
class DriftEstimator {
 public:
  [[nodiscard]] std::optional<std::string> configure(const DivsParams& params, int width,
                                                     int height);

  /// \brief Processes a selected replay frame at \a position against \a route. A frame the
  /// stream does not accept is refused and counted; it advances nothing (not even the
  /// correspondence).
  [[nodiscard]] DriftResult step(const ImageView& frame, const StepPosition& position,
                                 const TeachRoute& route);
  /// \brief The same for the frame as \a remap moves its columns (heading stabilisation):
  /// exactly step(remap.apply(frame), …), without the remapped frame going through memory.
  [[nodiscard]] DriftResult step(const ImageView& frame, const ColumnRemap& remap,
                                 const StepPosition& position, const TeachRoute& route);

  /// \brief New time zero (after a manoeuvre): the stream refills, selection restarts.
  void timeZero();
  /// \brief Start of a new replay: time zero and the correspondence from teach frame 0.
  void restart();

  [[nodiscard]] const DivsStream& stream() const { return stream_; }
  /// \brief DivsStream::sampleChangeImage() on the stream (after configure(); allocates).
  void sampleChangeImage(int step) { stream_.sampleChangeImage(step); }
  /// \brief The shift vector of the last valid step (2d−1 values, index s + d − 1).
  [[nodiscard]] std::span<const double> shiftVector() const { return shift_vector_; }
  /// \brief Frames step() refused since configure().
  [[nodiscard]] std::uint64_t refusedFrames() const { return stream_.refusedFrames(); }

 private:
  DriftResult step(const ImageView& frame, const ColumnRemap* remap, const StepPosition& position,
                   const TeachRoute& route);
  DivsParams params_;
  DivsStream stream_;
  Correspondence correspondence_;
  ShiftEstimator estimator_;
  ShiftSelector selector_;
  std::vector<double> shift_vector_;
  std::vector<double> candidate_vector_;    // visual correspondence scratch
  std::vector<double> screened_peaks_;      // the visual search's screened peak per candidate
  std::vector<ChangeValue> teach_scratch_;  // a decoded teach vector
  std::vector<int> pair_counts_;
  std::size_t visual_index_ = 0;
  // The route whose teach windows the visual search has cached (its vectors' or codes' data).
  const void* cached_route_ = nullptr;
};

}  // namespace divsnav::core
