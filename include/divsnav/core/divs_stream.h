#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/image_view.h"
#include "divsnav/core/otsu.h"
#include "divsnav/core/params.h"
#include "divsnav/core/simd_level.h"

namespace divsnav::core {

struct DifferenceKernels;  // src/core/difference_kernels.h
class ColumnRemap;

/// \brief One value of a change vector: a sum of change-image pixels over a column bin.
using ChangeValue = float;

/// \brief Rows of the (downscaled) image that the change vector's bins sum over.
enum class BinnedRows {
  kUpperHalf,  ///< rows 0 … ⌊m/2⌋−1, the paper's eq. 8
  kAll,        ///< every row (images that hold only the region of interest, e.g. the ground)
};

/// \brief The Differential Visual Stream of one camera: difference images, Otsu binary images,
/// the change image and the change vector over the last w binary images (eqs. 4–8).
///
/// Each pushed frame I_k (a selected frame) is differenced with the previous one,
/// D = |I_{k−1} − I_k|; Otsu's threshold T of D's histogram over the configured region gives
/// the binary image B = [D > T] (B = 0 when D is all zero). The change vector is
/// v_j = Σ_{bin j} C with C = (1/w) Σ_{last w} B over the upper half of the image, rows
/// 0 … ⌊m/2⌋−1 (or every row, BinnedRows::kAll), bin j covering columns
/// ⌊j·n/d⌋ … ⌊(j+1)·n/d⌋−1.
///
/// Per-frame cost does not depend on w: the stream keeps each binary image's per-bin counts in
/// a ring and a running total, so v_j = total_j / w exactly equals the from-scratch mean.
/// One pass over the frame: D of each row is computed (with the copy of I_k into the
/// previous-frame buffer) and histogrammed at once — the floor's work, one increment per pixel.
/// The upper half's D stays in a cache-resident buffer; once T is known, one vector pass over
/// it counts B per column, and a bin's count is the sum of its columns'. The per-pixel kernels
/// run at a SimdLevel chosen at run time (every level gives the same results).
/// The full change image C (eq. 6) is kept only when configure() is asked to (for logs).
///
/// State machine: unconfigured → (configure) → empty → (push) → filling (fewer than w binary
/// images since time zero) → ready. reset() returns to empty (a new time zero).
///
/// configure() allocates and is not real-time safe; push(), reset() and the accessors are
/// real-time safe (no allocation, no I/O). Not thread-safe.
class DivsStream {
 public:
  DivsStream() = default;
  ~DivsStream() = default;
  DivsStream(const DivsStream&) = delete;
  DivsStream& operator=(const DivsStream&) = delete;
  DivsStream(DivsStream&&) = default;
  DivsStream& operator=(DivsStream&&) = default;

  /// \brief Prepares the stream for frames of \a width × \a height pixels (before downscale).
  /// \param[in] keep_change_image also maintain the full change image C (costs a second pass).
  /// \param[in] binned rows the change vector sums over (the paper: the upper half).
  /// \return std::nullopt on success, otherwise why the parameters cannot be used.
  [[nodiscard]] std::optional<std::string> configure(const DivsParams& params, int width,
                                                     int height, bool keep_change_image = false,
                                                     BinnedRows binned = BinnedRows::kUpperHalf);

  /// \brief Adds the next selected frame. A frame that accepts() refuses (no pixels, or not
  /// the configured size) is refused and counted (refusedFrames()); the stream is unchanged.
  /// \return true when this frame was taken and a change vector is available after it
  /// (ready()); false after a refused frame.
  bool push(const ImageView& frame);
  /// \brief The same as push(remap.apply(frame)), bit for bit, without the remapped frame
  /// going through memory: each row is remapped as the one pass reaches it (heading
  /// stabilisation). A \a remap of another size than the frame's is refused like a frame of
  /// the wrong size. Real-time safe.
  bool push(const ImageView& frame, const ColumnRemap& remap);
  /// \brief True when \a frame has pixels and the configured size: push() would take it.
  [[nodiscard]] bool accepts(const ImageView& frame) const {
    return frame.valid() && frame.width == input_width_ && frame.height == input_height_;
  }
  /// \brief Frames push() refused since configure().
  [[nodiscard]] std::uint64_t refusedFrames() const { return refused_frames_; }

  /// \brief Declares a time zero: every earlier frame is forgotten.
  void reset();

  /// \brief Runs the per-pixel kernels at \a level from now on (defaultSimdLevel() until
  /// called). Results never depend on the level. Real-time safe.
  /// \return false, and no change, when this CPU cannot run \a level.
  bool setSimdLevel(SimdLevel level);
  [[nodiscard]] SimdLevel simdLevel() const { return simd_level_; }

  /// \brief True once w binary images have accumulated since the last time zero.
  [[nodiscard]] bool ready() const { return binary_count_ >= window_frames_; }
  /// \brief Binary images accumulated since the last time zero, saturating at w.
  [[nodiscard]] int binaryCount() const { return binary_count_; }
  /// \brief The current change vector v (d values), v_j = float(double(total_j) / w).
  /// Meaningful only when ready().
  [[nodiscard]] std::span<const ChangeValue> changeVector() const { return change_vector_; }
  /// \brief Running per-bin totals Σ_{last w} Σ_{bin} B (integers; v = total / w).
  [[nodiscard]] std::span<const std::uint32_t> binTotals() const { return totals_; }
  /// \brief True when the last pushed frame was identical to the one before it (an all-zero
  /// difference image): a robot that moves never sees that, a stalled camera repeating its
  /// frame or a blank image does. False after reset() and for the first frame.
  [[nodiscard]] bool lastDifferenceEmpty() const { return last_difference_empty_; }
  /// \brief Otsu threshold T used for the last binary image.
  [[nodiscard]] std::uint8_t lastThreshold() const { return last_threshold_; }
  /// \brief Histogram of the last difference image over the Otsu region.
  [[nodiscard]] const Histogram256& lastHistogram() const { return histogram_; }
  /// \brief Per-pixel count Σ_{last w} B over the whole (downscaled) image, row-major
  ///        width() × height(); C = count / w. Empty unless configured with keep_change_image.
  [[nodiscard]] std::span<const std::uint8_t> changeCounts() const { return change_counts_; }
  /// \brief Also maintains the change image at every \a step-th pixel of every \a step-th row
  /// of the processed image (rows and columns 0, step, 2·step, …): the flight log's change
  /// images, for a fraction of the full change image's cost (no second pass over the frame).
  /// Call after configure(), which turns it off; \a step 0 turns it off. Allocates: not
  /// real-time safe. Declares a time zero (as reset()).
  void sampleChangeImage(int step);
  /// \brief Per-pixel count Σ_{last w} B at the sampled pixels, row-major sampledWidth() ×
  /// sampledHeight() (C = count / w there, exactly the full change image's value). Empty
  /// unless sampleChangeImage() turned it on.
  [[nodiscard]] std::span<const std::uint8_t> sampledChangeCounts() const {
    return sampled_counts_;
  }
  [[nodiscard]] int sampledWidth() const { return sampled_width_; }
  [[nodiscard]] int sampledHeight() const { return sampled_height_; }
  /// \brief Processed image width and height (after downscale), pixels.
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] int bins() const { return bins_; }
  [[nodiscard]] int windowFrames() const { return window_frames_; }

 private:
  const std::uint8_t* downscaled(const ImageView& frame);
  bool push(const ImageView& frame, const ColumnRemap* remap);

  int input_width_ = 0;
  int input_height_ = 0;
  int width_ = 0;
  int height_ = 0;
  int upper_rows_ = 0;
  int bins_ = 0;
  int window_frames_ = 0;
  int downscale_ = 1;
  OtsuRegion region_ = OtsuRegion::kFull;
  bool keep_change_image_ = false;
  std::uint64_t refused_frames_ = 0;

  bool have_previous_ = false;
  int binary_count_ = 0;
  int ring_head_ = 0;
  std::uint8_t last_threshold_ = 0;
  bool last_difference_empty_ = false;
  Histogram256 histogram_{};

  std::vector<std::uint8_t> previous_;  // previous frame, width × height
  std::vector<std::uint8_t> scaled_;    // downscaled current frame (downscale > 1)
  int block_rows_ = 1;                  // rows per block of the one pass
  // D: the upper rows plus one block for the others, or the whole image (change image)
  std::vector<std::uint8_t> difference_;
  std::vector<std::uint16_t> column_counts_;  // per column: Σ B over the upper rows
  std::vector<std::uint8_t> remapped_row_;    // one remapped row (push with a ColumnRemap)
  std::vector<std::uint8_t> remapped_;        // the remapped frame, before a downscale only
  std::vector<int> bin_begin_;                // d + 1 column boundaries of the bins
  SimdLevel simd_level_ = defaultSimdLevel();
  const DifferenceKernels* kernels_ = nullptr;
  std::vector<std::uint32_t> ring_;          // w × d per-bin counts of each binary image
  std::vector<std::uint32_t> totals_;        // d running totals over the ring
  std::vector<ChangeValue> change_vector_;   // d values, totals / w
  std::vector<std::uint8_t> binary_ring_;    // w × width × height, only with the change image
  std::vector<std::uint8_t> change_counts_;  // width × height, only with the change image
  int sample_step_ = 0;                      // sampled change image: 0 off
  int sampled_width_ = 0;
  int sampled_height_ = 0;
  std::vector<std::uint8_t> sampled_difference_;  // D at the sampled pixels
  std::vector<std::uint8_t> sampled_ring_;        // w × sampled pixels of B
  std::vector<std::uint8_t> sampled_counts_;      // Σ B at the sampled pixels
};

}  // namespace divsnav::core
