#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/divs_stream.h"
#include "divsnav/core/ground_lateral_estimator.h"
#include "divsnav/core/image_view.h"
#include "divsnav/core/param_info.h"
#include "divsnav/core/params.h"

namespace divsnav::core {

/// \brief Camera mount and ground grid of the ground profile (beyond the paper).
///
/// Each field is declared once here with its unit; forEachGroundParam() lists them.
struct GroundParams {
  int bins = 32;                  ///< lateral bins of the ground vector; 0 = no ground profile
  double half_width_m = 0.8;      ///< the grid spans lateral positions ±half_width_m
  double far_m = 6.0;             ///< farthest ground distance in the grid, metres
  double max_offset_m = 0.5;      ///< largest lateral offset the comparison searches, metres
  double camera_height_m = 0.5;   ///< height of the camera's centre above a flat floor
  double camera_pitch_deg = 0.0;  ///< downward tilt of the optical axis, degrees
  double camera_hfov_deg = 60.0;  ///< horizontal field of view, degrees (centred pinhole)
  double camera_forward_m = 0.0;  ///< optical centre ahead of the robot's turning centre, metres
  /// Box downscale of the frame before the grid samples it (1: the frame itself), factor: each
  /// source pixel the rounded mean of downscale × downscale frame pixels.
  int downscale = 1;
  friend bool operator==(const GroundParams&, const GroundParams&) = default;
};

/// \brief Calls visit(const ParamInfo&, int&|double&) for every ground parameter, in
/// declaration order. The single list of the ground profile's parameters.
template <typename Params, typename Visitor>
void forEachGroundParam(Params& params, Visitor&& visit) {
  visit(ParamInfo::integer("ground_bins", "bins", 0, 1024,
                           "lateral bins of the ground change vector (0: off)"),
        params.bins);
  visit(ParamInfo::real("ground_half_width", "m", 0.05, 20.0, "lateral half-width of the grid"),
        params.half_width_m);
  visit(ParamInfo::real("ground_far", "m", 0.2, 100.0, "farthest ground distance in the grid"),
        params.far_m);
  visit(ParamInfo::real("ground_max_offset", "m", 0.01, 20.0,
                        "largest lateral offset the ground comparison searches"),
        params.max_offset_m);
  visit(ParamInfo::real("camera_height", "m", 0.01, 10.0, "camera height above the floor"),
        params.camera_height_m);
  visit(ParamInfo::real("camera_pitch", "deg", -45.0, 60.0, "downward tilt of the camera"),
        params.camera_pitch_deg);
  visit(ParamInfo::real("camera_hfov", "deg", 1.0, 170.0, "camera horizontal field of view"),
        params.camera_hfov_deg);
  visit(ParamInfo::real("camera_forward", "m", -2.0, 2.0,
                        "camera ahead of the robot's turning centre"),
        params.camera_forward_m);
  visit(ParamInfo::integer("ground_downscale", "factor", 1, 4,
                           "box downscale of the frame the floor grid samples"),
        params.downscale);
}

/// \brief Checks \a params; std::nullopt when valid, otherwise one sentence saying why not.
[[nodiscard]] std::optional<std::string> validate(const GroundParams& params);

/// \brief The Differential Visual Stream of the floor in front of the robot, binned by lateral
/// position on the floor instead of by image column (beyond the paper).
///
/// Source: the frame, box-downscaled by GroundParams::downscale (each source pixel the rounded
/// mean of downscale × downscale frame pixels; a pinhole camera whose focal length and centre
/// are 1/downscale of the frame's). Source rows and columns are "image" rows and columns below.
///
/// Grid: floor positions x forward of the robot's turning centre (camera_forward_m plus the
/// camera's floor distance of every second image row below the horizon, out to far_m; rows
/// that look at or past the vertical are not used) by y lateral ±half_width_m in 2·bins cells,
/// left to right as the image columns are; far rows first.
///
/// Each pushed frame is sampled at the grid's cells as seen by a camera whose robot is yawed
/// \a yaw_rad to the left of the grid's reference heading about its turning centre — each cell
/// the mean of the pixels between two image rows and across two cells' width centred on the
/// cell — then fed to a DivsStream with the method's w and Otsu region whose bins span the
/// whole grid: the ground vector g has bins lateral bins of 2·half_width_m/bins metres.
///
/// A cell whose footprint is outside the frame in any frame since the last time zero keeps one
/// value until the next time zero, so it never changes: a yaw that moves the edge of the
/// visible floor across cells creates no change there.
///
/// Comparing a replay g with the teach g at the same place (GroundLateralEstimator) gives
/// L ≈ y + X_g·ψ: the lateral offset of the floor about X_g = effectiveDistance_m() ahead of the
/// turning centre, with y the centre's offset and ψ the heading error of the grid's reference
/// heading. X_g is where the comparison's weight sits: once per w frames of a ready stream the
/// profile compares its own vector with the vectors its change image gives when every grid row
/// is moved sideways by its distance times ±kCalibrationYaw_rad, and takes the slope of the
/// offsets read (before the first such reading, or when it is inconclusive: the mean row
/// distance).
///
/// State machine: unconfigured → (configure) → empty → (push) → filling → ready; reset()
/// returns to empty and clears the outside-the-frame marks. configure() allocates; push() and
/// reset() are real-time safe (no allocation, no I/O). Not thread-safe.
class GroundProfile {
 public:
  /// \brief Unconfigured, at widestSimdLevel().
  GroundProfile();
  /// \brief Prepares for \a width × \a height frames. \return std::nullopt or why not.
  [[nodiscard]] std::optional<std::string> configure(const GroundParams& ground,
                                                     const DivsParams& divs, int width, int height);
  /// \brief Yaw of the virtual comparison that measures effectiveDistance_m(), radians.
  static constexpr double kCalibrationYaw_rad = 0.035;

  /// \brief Adds the next selected frame, seen with the robot yawed \a yaw_rad (+ = left) about
  /// its turning centre from the grid's reference heading. \return true when the frame was
  /// taken and a ground vector is available (ready()); false for a frame without pixels or of
  /// another size (refused, the stream unchanged). Real-time safe.
  bool push(const ImageView& frame, double yaw_rad);
  /// \brief A time zero: every earlier frame is forgotten. Real-time safe.
  void reset();
  /// \brief Runs the per-pixel kernels (projection, footprint sums, the stream's) at \a level
  /// (at first widestSimdLevel()): the same results at every level. \return false, and no
  /// change, when this CPU cannot run it.
  bool setSimdLevel(SimdLevel level) { return stream_.setSimdLevel(level); }
  [[nodiscard]] SimdLevel simdLevel() const { return stream_.simdLevel(); }

  [[nodiscard]] bool enabled() const { return bins_ > 0; }
  [[nodiscard]] bool ready() const { return enabled() && stream_.ready(); }
  /// \brief The ground vector (bins() values); meaningful only when ready().
  [[nodiscard]] std::span<const ChangeValue> vector() const { return stream_.changeVector(); }
  [[nodiscard]] int bins() const { return bins_; }
  /// \brief Lateral width of one bin, metres.
  [[nodiscard]] double binWidth_m() const { return bin_width_m_; }
  /// \brief X_g of L = y + X_g·ψ, metres ahead of the turning centre: the last calibration
  /// (see the class), else the mean of rowDistances_m().
  [[nodiscard]] double effectiveDistance_m() const { return effective_distance_m_; }
  /// \brief Floor distance of each grid row ahead of the turning centre, metres (far first).
  [[nodiscard]] std::span<const double> rowDistances_m() const { return row_distance_m_; }
  /// \brief The last sampled grid (gridWidth() × gridHeight(), row-major; far rows first).
  [[nodiscard]] std::span<const std::uint8_t> grid() const { return grid_; }
  [[nodiscard]] int gridWidth() const { return grid_width_; }
  [[nodiscard]] int gridHeight() const { return grid_height_; }

 private:
  void sampleGrid(const ImageView& frame, double yaw_rad);
  void calibrate();
  // The offset read between the vector and the change image moved by row_shift_cells_ · sign.
  [[nodiscard]] GroundLateral readVirtualYaw(double sign);

  GroundParams params_;
  int bins_ = 0;
  int width_ = 0;
  int height_ = 0;
  int grid_width_ = 0;
  int grid_height_ = 0;
  int source_width_ = 0;  // the source the grid samples: the frame, or its box downscale
  int source_height_ = 0;
  double focal_px_ = 0.0;  // the source's pinhole: focal length and centre, source pixels
  double centre_u_px_ = 0.0;
  double centre_v_px_ = 0.0;
  double bin_width_m_ = 0.0;
  double effective_distance_m_ = 0.0;
  double mean_distance_m_ = 0.0;
  std::vector<double> row_distance_m_;  // floor distance of each grid row from the centre
  std::vector<std::uint8_t> grid_;
  std::vector<std::uint8_t> source_;  // the box-downscaled frame (downscale > 1; rows ≥ first_row_)
  // Each grid cell's footprint in the current frame, recomputed every frame (separate arrays,
  // so that computing them vectorises): its lower image row (it also covers the one above),
  // -1 when outside the frame; its first image column and one past its last.
  std::vector<int> footprint_row_;
  std::vector<int> footprint_begin_;
  std::vector<int> footprint_end_;
  int first_row_ = 0;           // first image row a footprint may cover
  std::vector<double> edge_u_;  // per cell edge of two grid rows (the one projected, the next)
  std::vector<double> edge_v_;
  std::vector<double> edge_keep_;  // 1: the edge is in front of the camera, 0: not
  std::vector<float> reciprocal_;  // 1 / n for the pixel counts of a footprint
  // Running sums of image row pairs (footprint sums at the AVX2 levels): one pitch-wide row
  // per image row below first_row_, and the span of columns each is summed over this frame
  // (see FootprintPrefix).
  std::vector<std::uint16_t> pair_prefix_;
  std::vector<int> prefix_span_begin_;
  std::vector<int> prefix_span_end_;
  std::vector<int> row_last_;  // per grid row: the last image row its footprints lie on
  std::size_t prefix_pitch_ = 0;
  std::vector<std::uint8_t> outside_;  // per grid cell: outside the frame since the time zero
  DivsStream stream_;
  // Calibration of effective_distance_m_.
  GroundLateralEstimator calibration_estimator_;
  std::vector<double> row_shift_cells_;      // per grid row: cells moved by the calibration yaw
  std::vector<double> virtual_sums_;         // bins values
  std::vector<ChangeValue> virtual_vector_;  // bins values
  int frames_since_calibration_ = 0;
};

}  // namespace divsnav::core
