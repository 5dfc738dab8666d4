#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "divsnav/core/image_view.h"
#include "divsnav/core/simd_level.h"

namespace divsnav::core {

/// \brief Moves whole columns of a frame: output column u is input column source[u], or black.
///
/// Heading stabilisation turns a frame about the camera's vertical axis; in a pinhole image
/// that is a remapping of columns, the same for every row. A per-pixel gather through the map
/// costs a dependent load per pixel (0.2 ms at 640×480); but the map is monotonic and almost
/// everywhere a shift — neighbouring output columns come from neighbouring input columns —,
/// so setMap() splits it once per frame into runs that apply() copies with memcpy, and only
/// the columns between runs (where the turn stretches or squeezes the image) are gathered one
/// by one. The output is exactly the per-pixel gather's.
///
/// The copies are inline vector moves at the AVX2 levels (a library memcpy call per run of a
/// few hundred bytes costs more than the copy; divs-bench's UpdateStabilised), memcpy at the
/// portable level.
///
/// Real-time safe after configure(): setMap() and apply() do not allocate.
class ColumnRemap {
 public:
  /// \brief Sizes the buffers for frames of \a width × \a height pixels (allocates).
  void configure(int width, int height);

  /// \brief Takes the map for the next frames: \a source[u] is the input column of output
  /// column u, or any negative value (or ≥ width) for a black column. \a source.size() must
  /// be the configured width; otherwise the map is refused and false returned.
  bool setMap(std::span<const int> source);

  /// \brief Writes the remapped \a frame (configured size) into this object's buffer.
  /// \return a view of it, valid until the next apply() or configure(); an invalid view when
  /// \a frame is not of the configured size.
  [[nodiscard]] ImageView apply(const ImageView& frame);

  /// \brief Writes one remapped row: \a in is a row of a frame of the configured width,
  /// \a out receives width() pixels (the two may not overlap). What apply() does for each
  /// row, for a consumer that takes the frame row by row (DivsStream::push()) without the
  /// whole remapped frame going through memory.
  void remapRow(const std::uint8_t* in, std::uint8_t* out) const;

  /// \brief The difference of the remapped row \a in with \a previous, without the remapped
  /// row going through memory: d[u] = |r[u] − previous[u]|, then previous[u] = r[u], for u <
  /// width(), where r is what remapRow(in, r) writes. What DivsStream::push() does with each
  /// remapped row, in one pass over the frame's row. \a previous and \a d hold width() bytes;
  /// none of the three may overlap.
  void differenceRow(const std::uint8_t* in, std::uint8_t* previous, std::uint8_t* d) const;
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }

  /// \brief Copies at \a level (at first defaultSimdLevel()): the same rows at every level.
  /// \return false, and no change, when this CPU cannot run it.
  bool setSimdLevel(SimdLevel level);
  [[nodiscard]] SimdLevel simdLevel() const { return simd_level_; }

  /// \brief The runs of the current map, for tests and benchmarks: copied runs (at least
  /// kMinCopyRun columns), black runs and gathered runs.
  [[nodiscard]] int runCount() const { return run_count_; }

  /// Runs shorter than this are gathered: a memcpy call costs more than a few loads.
  static constexpr int kMinCopyRun = 16;

 private:
  enum class RunKind : std::uint8_t { kCopy, kBlack, kGather };
  struct Run {
    RunKind kind = RunKind::kCopy;
    int begin = 0;   // first output column
    int length = 0;  // columns
    int source = 0;  // kCopy: the input column of `begin`
  };

  // The columns of a gathered run, one by one (every level's way).
  static void gatherRun(const Run& run, const int* source, const std::uint8_t* in,
                        std::uint8_t* out);
#if defined(__x86_64__)
  [[gnu::target("avx2")]] void remapRowAvx2(const std::uint8_t* in, std::uint8_t* out) const;
  [[gnu::target("avx2")]] void differenceRowAvx2(const std::uint8_t* in, std::uint8_t* previous,
                                                 std::uint8_t* d) const;
#endif

  SimdLevel simd_level_ = defaultSimdLevel();
  int width_ = 0;
  int height_ = 0;
  std::vector<int> source_;  // the map, negative for black
  std::vector<Run> runs_;    // capacity width_: never more runs than columns
  int run_count_ = 0;
  std::vector<std::uint8_t> output_;
};

}  // namespace divsnav::core
