#include "divsnav/core/ground_profile.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace divsnav::core {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Rays closer than this to the horizon (radians) do not meet the floor within the grid.
constexpr double kMinDepression_rad = 1e-3;

}  // namespace

std::optional<std::string> validate(const GroundParams& params) {
  std::optional<std::string> error;
  forEachGroundParam(params, [&](const NumericParamInfo& info, const auto& value) {
    const auto v = static_cast<double>(value);
    if (!error && !(v >= info.min && v <= info.max)) {  // NaN fails too
      error = std::string(info.name) + " must be within [" + std::to_string(info.min) + ", " +
              std::to_string(info.max) + "] " + std::string(info.unit);
    }
  });
  return error;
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
  col_lateral_m_.clear();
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
  focal_px_ = 0.5 * width / std::tan(0.5 * ground.camera_hfov_deg * kRadPerDeg);
  const double pitch = ground.camera_pitch_deg * kRadPerDeg;
  // Every second image row from the bottom up, while the floor it sees is within far_m.
  for (int v = height - 1; v >= 0; v -= 2) {
    const double depression = std::atan((v + 0.5 - 0.5 * height) / focal_px_) + pitch;
    if (depression < kMinDepression_rad) {
      break;
    }
    const double distance = ground.camera_height_m / std::tan(depression);
    if (distance > ground.far_m) {
      break;
    }
    row_distance_m_.push_back(distance);
  }
  std::reverse(row_distance_m_.begin(), row_distance_m_.end());  // far rows first
  if (row_distance_m_.size() < 2) {
    return "the camera sees less than two grid rows of floor within ground_far";
  }
  grid_width_ = 2 * bins_;
  grid_height_ = static_cast<int>(row_distance_m_.size());
  bin_width_m_ = 2.0 * ground.half_width_m / bins_;
  for (int j = 0; j < grid_width_; ++j) {
    col_lateral_m_.push_back(ground.half_width_m -
                             (j + 0.5) * 2.0 * ground.half_width_m / grid_width_);
  }
  double sum = 0.0;
  for (const double d : row_distance_m_) {
    sum += d;
  }
  effective_distance_m_ = sum / static_cast<double>(row_distance_m_.size());
  grid_.assign(static_cast<std::size_t>(grid_width_) * static_cast<std::size_t>(grid_height_), 0);
  // The farthest grid row's image row, less a margin for yaw, pitch and the two-row footprint.
  first_row_ = std::max(0, height - 2 * grid_height_ - 8);
  prefix_.assign(
      static_cast<std::size_t>(height - first_row_) * (static_cast<std::size_t>(width) + 1), 0);

  DivsParams grid_params = divs;
  grid_params.bins = bins_;
  grid_params.downscale = 1;
  return stream_.configure(grid_params, grid_width_, grid_height_, false, BinnedRows::kAll);
}

void GroundProfile::sampleGrid(const ImageView& frame, double yaw_rad) {
  const double pitch = params_.camera_pitch_deg * kRadPerDeg;
  const double cos_yaw = std::cos(yaw_rad);
  const double sin_yaw = std::sin(yaw_rad);
  const double cos_pitch = std::cos(pitch);
  const double sin_pitch = std::sin(pitch);
  const double h = params_.camera_height_m;
  const double cx = 0.5 * width_;
  const double cy = 0.5 * height_;
  const double half_cell = params_.half_width_m / grid_width_;
  // Row prefix sums of the rows the grid can touch: a cell is the mean over its footprint (two
  // image rows, the columns between its projected edges). Point samples would alias the floor
  // texture, whose pixels near the robot are ten times finer than a cell, so that an offset
  // that is not a whole number of cells would look like different floor altogether.
  const auto stride = static_cast<std::size_t>(width_) + 1;
  for (int v = first_row_; v < height_; ++v) {
    std::uint32_t* prefix = prefix_.data() + static_cast<std::size_t>(v - first_row_) * stride;
    const std::uint8_t* in = frame.row(v);
    prefix[0] = 0;
    for (int u = 0; u < width_; ++u) {
      prefix[u + 1] = prefix[u] + in[u];
    }
  }
  // Image column of a floor point in the frame of the camera yawed left by yaw_rad, then
  // pitched down; false when it is behind the camera.
  const auto project = [&](double x, double y, double& u, double& v) {
    const double forward = x * cos_yaw + y * sin_yaw;
    const double left = -x * sin_yaw + y * cos_yaw;
    const double z = forward * cos_pitch + h * sin_pitch;
    const double down = h * cos_pitch - forward * sin_pitch;
    if (z <= 1e-6) {
      return false;
    }
    u = cx - focal_px_ * left / z;
    v = cy + focal_px_ * down / z;
    return true;
  };
  std::uint8_t* out = grid_.data();
  for (int r = 0; r < grid_height_; ++r) {
    const double x = row_distance_m_[static_cast<std::size_t>(r)];
    for (int j = 0; j < grid_width_; ++j) {
      const double y = col_lateral_m_[static_cast<std::size_t>(j)];
      std::uint8_t value = 0;
      double u_left = 0.0;
      double u_right = 0.0;
      double v_left = 0.0;
      double v_right = 0.0;
      if (project(x, y + half_cell, u_left, v_left) &&
          project(x, y - half_cell, u_right, v_right)) {
        const auto u0 = static_cast<int>(std::floor(std::min(u_left, u_right)));
        const int u1 = std::max(u0 + 1, static_cast<int>(std::floor(std::max(u_left, u_right))));
        const auto v = static_cast<int>(std::floor(0.5 * (v_left + v_right)));
        if (u0 >= 0 && u1 <= width_ && v - 1 >= first_row_ && v < height_) {
          const std::uint32_t* p1 =
              prefix_.data() + static_cast<std::size_t>(v - first_row_) * stride;
          const std::uint32_t* p0 = p1 - stride;
          const std::uint32_t sum = p1[u1] - p1[u0] + p0[u1] - p0[u0];
          const auto count = static_cast<std::uint32_t>(2 * (u1 - u0));
          value = static_cast<std::uint8_t>((sum + count / 2) / count);
        }
      }
      *out++ = value;
    }
  }
}

bool GroundProfile::push(const ImageView& frame, double yaw_rad) {
  if (!enabled() || !frame.valid() || frame.width != width_ || frame.height != height_) {
    return ready();  // contract violation: the frame is ignored, the stream is unchanged
  }
  sampleGrid(frame, yaw_rad);
  return stream_.push(ImageView{grid_.data(), grid_width_, grid_height_, grid_width_});
}

}  // namespace divsnav::core
