#include "divsnav/core/ground_profile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "box_downscale.h"
#include "difference_kernels.h"
#include "divsnav/core/floor_to_int.h"
#include "divsnav/core/units.h"

namespace divsnav::core {
namespace {

// Rays closer than this to the horizon (radians) do not meet the floor within the grid; rays
// closer than this to the vertical (or past it) do not look at the floor ahead.
constexpr double kMinDepression_rad = 1e-3;
constexpr double kMaxDepression_rad = 0.5 * std::numbers::pi - 1e-3;

// What step 1 of GroundProfile::sampleGrid() reads and writes (locals of plain types, so that
// the stores cannot alias them and the loops vectorise).
struct Projection {
  const double* row_distance_m;
  int grid_height;
  int grid_width;
  double cos_yaw, sin_yaw, cos_pitch, sin_pitch;
  double h, a, cx, cy, half_width_m, focal_px;
  int width_px, first_row, height_px;
  double* edge_u;
  double* edge_v;
  double* edge_keep;
  int* footprint_row;
  int* footprint_begin;
  int* footprint_end;
  // Per image row pair (slot v − first_row − 1 for the pair whose lower row is v, as in
  // FootprintPrefix): the span of columns the footprints on it cover, widened here to each
  // grid row's first and one-past-last column (the caller empties them first).
  int* span_begin;
  int* span_end;
  // Per grid row: the last image row its footprints lie on (−1: none inside).
  int* row_last;
};

// Step 1, compiled once per SIMD level below (IEEE operations, no contraction: the same
// footprints at every level).
[[gnu::always_inline]] inline void projectFootprints(const Projection& p) {
  const double cos_yaw = p.cos_yaw;
  const double sin_yaw = p.sin_yaw;
  const double cos_pitch = p.cos_pitch;
  const double sin_pitch = p.sin_pitch;
  const double h = p.h;
  const double a = p.a;
  const double cx = p.cx;
  const double cy = p.cy;
  const double half_width_m = p.half_width_m;
  const double focal_px = p.focal_px;
  const int grid_width = p.grid_width;
  const double cell_m = 2.0 * half_width_m / grid_width;
  const int edges = grid_width + 1;
  // 1. Each cell's footprint: two image rows (its centre's and the one above), across the
  // image columns between its projected edges widened by half the cell on either side. The
  // floor point of an edge is seen by the camera of a robot yawed left by yaw_rad about its
  // turning centre (the camera a ahead of it), then pitched down.
  //
  // 1a. Grid row r's edges, projected into half \a buffer (0, 1) of the edge arrays (no branch and
  // no dependency between edges, so the compiler vectorises it: a division per edge, 6 000 a
  // frame). Row r + 1's are projected before row r's cells read row r's, so that the cells'
  // loads, one edge apart from the vector stores that made them, do not wait for those stores.
  const auto projectEdges = [&](int r, std::ptrdiff_t buffer) {
    double* __restrict edge_u = p.edge_u + buffer * edges;
    double* __restrict edge_v = p.edge_v + buffer * edges;
    double* __restrict edge_keep = p.edge_keep + buffer * edges;
    const double x = p.row_distance_m[r];
    for (int e = 0; e < edges; ++e) {
      const double y = half_width_m - e * cell_m;
      const double forward = x * cos_yaw + y * sin_yaw - a;
      const double left = -x * sin_yaw + y * cos_yaw;
      const double z = forward * cos_pitch + h * sin_pitch;
      const double down = h * cos_pitch - forward * sin_pitch;
      // Every operation done for every edge, the invalid ones' results multiplied away: a
      // conditional floating-point operation would keep the loop scalar (and this file is
      // built with -fno-trapping-math: see src/core/CMakeLists.txt).
      const bool valid = z > 1e-6;
      const double keep = valid ? 1.0 : 0.0;
      const double inverse = focal_px / (valid ? z : 1.0);
      edge_u[e] = cx - left * inverse * keep;
      edge_v[e] = cy + down * inverse * keep;
      edge_keep[e] = keep;
    }
  };
  projectEdges(0, 0);
  for (int r = 0; r < p.grid_height; ++r) {
    if (r + 1 < p.grid_height) {
      projectEdges(r + 1, (r + 1) & 1);
    }
    const std::ptrdiff_t buffer = r & 1;
    const double* __restrict edge_u = p.edge_u + buffer * edges;
    const double* __restrict edge_v = p.edge_v + buffer * edges;
    const double* __restrict edge_keep = p.edge_keep + buffer * edges;
    // 1b. The cells between consecutive edges, without a branch (so it vectorises too): every
    // cell computes a footprint, those outside the frame are told by row −1. Coordinates are
    // clamped into the frame before they become integers (an out-of-range conversion is
    // undefined), which changes none of the cells inside it.
    const std::ptrdiff_t first_cell = static_cast<std::ptrdiff_t>(r) * grid_width;
    int* __restrict rows = p.footprint_row + first_cell;
    int* __restrict begins = p.footprint_begin + first_cell;
    int* __restrict ends = p.footprint_end + first_cell;
    const int width_px = p.width_px;
    const double width = width_px;
    const double lowest_v = p.first_row + 1;
    const double height = p.height_px;
    for (int e = 1; e < edges; ++e) {
      const double previous_u = edge_u[e - 1];
      const double u = edge_u[e];
      const double v_mid = 0.5 * (edge_v[e - 1] + edge_v[e]);
      const double half = 0.5 * std::abs(u - previous_u);
      const double left_u = std::min(previous_u, u) - half;
      const double right_u = std::max(previous_u, u) + half;
      // & rather than &&: no branch (every comparison is cheap and side-effect free).
      const bool inside = (edge_keep[e] != 0.0) & (edge_keep[e - 1] != 0.0) & (left_u >= 0.0) &
                          (right_u <= width) & (v_mid >= lowest_v) & (v_mid < height);
      // Truncation is floor here: every coordinate used is ≥ 0 (std::floor is a libm call on
      // baseline x86-64, and this runs 6 000 times a frame).
      const auto u0 = static_cast<int>(inside ? left_u : 0.0);
      const auto u1_raw = static_cast<int>(inside ? right_u : 0.0);
      const int u1 = u1_raw > u0 ? u1_raw : u0 + 1;
      const auto row = static_cast<int>(inside ? v_mid : 0.0);
      rows[e - 1] = (inside & (u1 <= width_px)) ? row : -1;
      begins[e - 1] = u0;
      ends[e - 1] = u1;
    }
    // 1c. The row's extent: reductions over its cells, in a loop of their own and without a
    // selection (either keeps a loop scalar). As unsigned numbers the rows outside (−1) are
    // the largest there are, and outside = −1 (all bits) or 0 masks the columns. Then every
    // pair of image rows the row's footprints lie on spans at least its columns.
    unsigned lowest_row = std::numeric_limits<unsigned>::max();
    int highest_row = -1;
    unsigned first_column = std::numeric_limits<unsigned>::max();
    int end_column = 0;
    for (int c = 0; c < grid_width; ++c) {
      const int row = rows[c];
      const int outside = row >> 31;  // arithmetic shift: −1 or 0
      lowest_row = std::min(lowest_row, static_cast<unsigned>(row));
      highest_row = std::max(highest_row, row);
      first_column = std::min(first_column, static_cast<unsigned>(begins[c] | outside));
      end_column = std::max(end_column, ends[c] & ~outside);
    }
    p.row_last[r] = highest_row;
    if (highest_row >= 0) {  // a cell inside: the minima are its values, within int
      for (int v = static_cast<int>(lowest_row); v <= highest_row; ++v) {
        const std::ptrdiff_t slot = v - p.first_row - 1;
        p.span_begin[slot] = std::min(p.span_begin[slot], static_cast<int>(first_column));
        p.span_end[slot] = std::max(p.span_end[slot], end_column);
      }
    }
  }
}

void projectFootprintsPortable(const Projection& p) {
  projectFootprints(p);
}
#if defined(__x86_64__)
[[gnu::target("avx2")]] void projectFootprintsAvx2(const Projection& p) {
  projectFootprints(p);
}
// 512-bit vectors: GCC prefers 256-bit ones even where AVX-512 is enabled, unless told (clang,
// which only analyses this file, has no such target option).
#if defined(__clang__)
[[gnu::target("avx512f,avx512dq,avx512vl,avx512bw")]]
#else
[[gnu::target("avx512f,avx512dq,avx512vl,avx512bw,prefer-vector-width=512")]]
#endif
void projectFootprintsAvx512(const Projection& p) {
  projectFootprints(p);
}
#endif

}  // namespace

std::optional<std::string> validate(const GroundParams& params) {
  std::optional<std::string> error;
  forEachGroundParam(params, [&](const ParamInfo& info, const auto& value) {
    const auto v = static_cast<double>(value);
    if (!error && !(v >= info.min && v <= info.max)) {  // NaN fails too
      error = std::string(info.name) + " must be within [" + std::to_string(info.min) + ", " +
              std::to_string(info.max) + "] " + std::string(info.unit);
    }
  });
  return error;
}

GroundProfile::GroundProfile() {
  (void)stream_.setSimdLevel(widestSimdLevel());  // always supported
}

std::optional<std::string> GroundProfile::configure(const GroundParams& ground,
                                                    const DivsParams& divs, int width, int height) {
  if (auto error = validate(ground)) {
    return error;
  }
  params_ = ground;
  bins_ = ground.bins;
  width_ = width;
  height_ = height;
  row_distance_m_.clear();
  grid_.clear();
  grid_width_ = 0;
  grid_height_ = 0;
  if (bins_ == 0) {
    return std::nullopt;
  }
  if (ground.bins <= divs.correlation_window) {
    return "ground_bins must exceed e (the correlation window)";
  }
  if (width <= 0 || height <= 0) {
    return "the frame size must be positive";
  }
  // The grid samples the source: the frame, or its box downscale (a pinhole camera too, its
  // focal length and centre 1/downscale of the frame's).
  const int factor = ground.downscale;
  source_width_ = width / factor;
  source_height_ = height / factor;
  if (source_width_ < 2 || source_height_ < 2) {
    return "the frame size with ground_downscale " + std::to_string(factor) +
           " leaves less than 2 × 2 pixels";
  }
  focal_px_ = 0.5 * width / std::tan(0.5 * ground.camera_hfov_deg * kRadPerDeg) / factor;
  centre_u_px_ = 0.5 * width / factor;
  centre_v_px_ = 0.5 * height / factor;
  const double pitch = ground.camera_pitch_deg * kRadPerDeg;
  // Every second source row from the bottom up, while the floor it sees is within far_m. Rows
  // at or past the vertical (a steep pitch with a tall field of view) see no floor ahead.
  int farthest_row = source_height_;  // source row of the farthest grid row
  for (int v = source_height_ - 1; v >= 0; v -= 2) {
    const double depression = std::atan((v + 0.5 - centre_v_px_) / focal_px_) + pitch;
    if (depression > kMaxDepression_rad) {
      continue;
    }
    if (depression < kMinDepression_rad) {
      break;
    }
    const double distance = ground.camera_height_m / std::tan(depression);
    if (distance > ground.far_m) {
      break;
    }
    row_distance_m_.push_back(ground.camera_forward_m + distance);
    farthest_row = v;
  }
  std::reverse(row_distance_m_.begin(), row_distance_m_.end());  // far rows first
  if (row_distance_m_.size() < 2) {
    return "the camera sees less than two grid rows of floor ahead within ground_far";
  }
  grid_width_ = 2 * bins_;
  grid_height_ = static_cast<int>(row_distance_m_.size());
  bin_width_m_ = 2.0 * ground.half_width_m / bins_;
  double sum = 0.0;
  for (const double d : row_distance_m_) {
    sum += d;
  }
  mean_distance_m_ = sum / static_cast<double>(row_distance_m_.size());
  effective_distance_m_ = mean_distance_m_;
  grid_.assign(static_cast<std::size_t>(grid_width_) * static_cast<std::size_t>(grid_height_), 0);
  footprint_row_.assign(grid_.size(), -1);
  footprint_begin_.assign(grid_.size(), 0);
  footprint_end_.assign(grid_.size(), 0);
  outside_.assign(grid_.size(), 0);
  const double cell_m = 2.0 * ground.half_width_m / grid_width_;
  row_shift_cells_.resize(row_distance_m_.size());
  for (std::size_t r = 0; r < row_distance_m_.size(); ++r) {
    row_shift_cells_[r] = row_distance_m_[r] * std::tan(kCalibrationYaw_rad) / cell_m;
  }
  virtual_sums_.assign(static_cast<std::size_t>(bins_), 0.0);
  virtual_vector_.assign(static_cast<std::size_t>(bins_), 0.0F);
  frames_since_calibration_ = 0;
  if (auto error = calibration_estimator_.configure(bins_, divs.correlation_window, bin_width_m_,
                                                    ground.max_offset_m)) {
    return error;
  }
  // The farthest grid row's source row, less a margin for yaw, pitch and the two-row
  // footprint (33 rows of the frame).
  first_row_ = std::max(0, farthest_row - (32 / factor + 1));
  edge_u_.assign(2 * (static_cast<std::size_t>(grid_width_) + 1), 0.0);
  edge_v_.assign(2 * (static_cast<std::size_t>(grid_width_) + 1), 0.0);
  edge_keep_.assign(2 * (static_cast<std::size_t>(grid_width_) + 1), 0.0);
  // Rows first_row_ + 1 … height − 1 may hold a footprint's lower row; a pitch of whole
  // 32-byte lines keeps each row's sums aligned, and leaves at least one sum unused after the
  // last (the AVX2 level reads them as 32-bit words).
  prefix_pitch_ = (static_cast<std::size_t>(source_width_) + 2 + 15) / 16 * 16;
  const auto prefix_rows = static_cast<std::size_t>(std::max(0, source_height_ - first_row_ - 1));
  pair_prefix_.assign(prefix_rows * prefix_pitch_, 0);
  prefix_span_begin_.assign(prefix_rows, 0);
  prefix_span_end_.assign(prefix_rows, 0);
  row_last_.assign(row_distance_m_.size(), -1);
  reciprocal_.assign(2 * (static_cast<std::size_t>(source_width_) + 1), 0.0F);
  source_.assign(factor > 1 ? static_cast<std::size_t>(source_width_) *
                                  static_cast<std::size_t>(source_height_)
                            : 0,
                 0);
  for (std::size_t n = 1; n < reciprocal_.size(); ++n) {
    reciprocal_[n] = 1.0F / static_cast<float>(n);
  }

  DivsParams grid_params = divs;
  grid_params.bins = bins_;
  grid_params.downscale = 1;
  // The change image is kept: the calibration of effective_distance_m_ reads it.
  return stream_.configure(grid_params, grid_width_, grid_height_, true, BinnedRows::kAll);
}

void GroundProfile::reset() {
  stream_.reset();
  std::fill(outside_.begin(), outside_.end(), std::uint8_t{0});
  frames_since_calibration_ = 0;
}

void GroundProfile::sampleGrid(const ImageView& frame, double yaw_rad) {
  // No pair of image rows spans any column until the projection widens it (FootprintPrefix).
  std::fill(prefix_span_begin_.begin(), prefix_span_begin_.end(), source_width_);
  std::fill(prefix_span_end_.begin(), prefix_span_end_.end(), 0);
  const double pitch = params_.camera_pitch_deg * kRadPerDeg;
  const Projection projection{row_distance_m_.data(),
                              grid_height_,
                              grid_width_,
                              std::cos(yaw_rad),
                              std::sin(yaw_rad),
                              std::cos(pitch),
                              std::sin(pitch),
                              params_.camera_height_m,
                              params_.camera_forward_m,
                              centre_u_px_,
                              centre_v_px_,
                              params_.half_width_m,
                              focal_px_,
                              source_width_,
                              first_row_,
                              source_height_,
                              edge_u_.data(),
                              edge_v_.data(),
                              edge_keep_.data(),
                              footprint_row_.data(),
                              footprint_begin_.data(),
                              footprint_end_.data(),
                              prefix_span_begin_.data(),
                              prefix_span_end_.data(),
                              row_last_.data()};
#if defined(__x86_64__)
  if (stream_.simdLevel() == SimdLevel::kAvx512) {
    projectFootprintsAvx512(projection);
  } else if (stream_.simdLevel() == SimdLevel::kAvx2) {
    projectFootprintsAvx2(projection);
  } else {
    projectFootprintsPortable(projection);
  }
#else
  projectFootprintsPortable(projection);
#endif

  // 2. Each cell is the mean of its footprint. Point samples would alias the floor texture,
  // whose pixels near the robot are ten times finer than a cell: an offset that is not a whole
  // number of cells would then look like different floor altogether. A cell outside the frame
  // keeps the value it had until the next time zero. Where the CPU has AVX2 (the stream's SIMD
  // level) a footprint's sum is the difference of two 16-bit running sums of its row pair,
  // computed 16 columns at a time once a frame across each pair's span; the portable level
  // sums each footprint directly. The same integer sums either way.
  const FootprintCells footprints{footprint_row_.data(), footprint_begin_.data(),
                                  footprint_end_.data(), grid_.size(),
                                  static_cast<std::size_t>(grid_width_)};
  const FootprintPrefix scratch{pair_prefix_.data(),     prefix_span_begin_.data(),
                                prefix_span_end_.data(), row_last_.data(),
                                prefix_pitch_,           first_row_,
                                source_height_};
  differenceKernels(stream_.simdLevel())
      .footprint_means(footprints, scratch, frame.data, frame.stride_bytes, source_width_,
                       reciprocal_.data(), outside_.data(), grid_.data());
}

bool GroundProfile::push(const ImageView& frame, double yaw_rad) {
  if (!enabled() || !frame.valid() || frame.width != width_ || frame.height != height_) {
    return false;  // refused: the stream is unchanged and nothing may be read from it now
  }
  if (params_.downscale > 1) {
    // Only the rows a footprint may cover (first_row_ and below) are made.
    boxDownscale(frame, params_.downscale, first_row_, source_width_, source_height_,
                 source_.data());
    sampleGrid(ImageView{source_.data(), source_width_, source_height_, source_width_}, yaw_rad);
  } else {
    sampleGrid(frame, yaw_rad);
  }
  const bool is_ready =
      stream_.push(ImageView{grid_.data(), grid_width_, grid_height_, grid_width_});
  if (is_ready) {
    // At the first vector after a time zero, then once per w frames.
    if (frames_since_calibration_ == 0) {
      calibrate();
    }
    frames_since_calibration_ = (frames_since_calibration_ + 1) % stream_.windowFrames();
  }
  return is_ready;
}

GroundLateral GroundProfile::readVirtualYaw(double sign) {
  // Each grid row's change counts, moved right by its row shift (what a yaw to the left does
  // to the floor a row sees), summed into bins with linear weights. Cell c's centre, c + 0.5
  // cells, moved by the shift, is start + c / 2 bins (2 cells) from bin 0's centre: cells 2k
  // and 2k + 1 of a row are at start + k and start + 0.5 + k, so each parity of cells has one
  // weight and one first bin per row, and its sums are two shifted, scaled adds of its counts
  // (plain loops, which vectorise, instead of a floor and two branches per cell: divs-bench's
  // GroundGrid/640x480, which calibrates on one frame in w = 25, 25.2 → 24.6 µs a frame).
  std::fill(virtual_sums_.begin(), virtual_sums_.end(), 0.0);
  const std::span<const std::uint8_t> counts = stream_.changeCounts();
  double* __restrict sums = virtual_sums_.data();
  const int bins = bins_;
  for (int r = 0; r < grid_height_; ++r) {
    const std::uint8_t* __restrict row =
        counts.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(grid_width_);
    const double start = 0.5 * (0.5 + sign * row_shift_cells_[static_cast<std::size_t>(r)]) - 0.5;
    for (int parity = 0; parity < 2; ++parity) {
      const double position = start + 0.5 * parity;
      const int first = floorToInt(position);  // |position| is within a few bins
      const double weight = position - first;
      // Cell 2k + parity adds (1 − weight) of its count to bin first + k and weight of it to
      // bin first + k + 1, for the bins that exist.
      const double low_weight = 1.0 - weight;
      for (int k = std::max(0, -first); k < std::min(bins, bins - first); ++k) {
        sums[first + k] += low_weight * row[2 * k + parity];
      }
      for (int k = std::max(0, -first - 1); k < std::min(bins, bins - first - 1); ++k) {
        sums[first + k + 1] += weight * row[2 * k + parity];
      }
    }
  }
  const double scale = 1.0 / stream_.windowFrames();
  for (int j = 0; j < bins_; ++j) {
    virtual_vector_[static_cast<std::size_t>(j)] =
        static_cast<ChangeValue>(virtual_sums_[static_cast<std::size_t>(j)] * scale);
  }
  return calibration_estimator_.estimate(stream_.changeVector(), virtual_vector_);
}

void GroundProfile::calibrate() {
  const GroundLateral left = readVirtualYaw(1.0);
  const GroundLateral right = readVirtualYaw(-1.0);
  if (!left.valid || !right.valid || !(left.confidence > 0.0) || !(right.confidence > 0.0)) {
    return;  // a floor without structure: nothing to measure, nothing the floor steers by
  }
  const double distance =
      (left.lateral_m - right.lateral_m) / (2.0 * std::tan(kCalibrationYaw_rad));
  // Within the grid's rows, or not a reading of this geometry at all.
  if (distance >= row_distance_m_.back() && distance <= row_distance_m_.front()) {
    effective_distance_m_ = distance;
  }
}

}  // namespace divsnav::core
