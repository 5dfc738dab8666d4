#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "divsnav/core/divs_stream.h"
#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/core/params.h"
#include "divsnav/nav/nav_types.h"

namespace divsnav::nav {

/// \brief What a route's vectors were made with: the method's and the floor's parameters and
/// the camera's frame size. A replay must make its vectors the same way.
struct RouteParams {
  core::DivsParams divs;
  core::GroundParams ground;
  int width = 0;   ///< camera frame width, pixels (before downscale)
  int height = 0;  ///< camera frame height, pixels
};

/// \brief Why vectors made with \a replay cannot be compared with a route taught with
/// \a taught: a static sentence naming the first parameter that differs, or nullptr when they
/// can. Compared: the frame size, w, d, q, downscale, the Otsu region and the floor geometry
/// (every core::GroundParams parameter but the comparison's search range); the gains, limits,
/// selection and correspondence act on the comparison only and may differ. Real-time safe.
[[nodiscard]] const char* incompatibility(const RouteParams& taught, const RouteParams& replay);

/// \brief A taught route: what the robot recorded at every selected teach frame.
///
/// Two parallel tables, both in selection order:
/// - the **profile**, one entry per selected frame: time and distance since the teach start,
///   odometry pose in the teach's odometry frame and the operator's velocity command;
/// - the **vectors**, one entry per selected frame that had a change vector (the teach stream
///   was ready): time, distance, the d-bin change vector and, when the route has them, the
///   ground vector (core::GroundProfile) of the same frame; readable as a core::TeachRoute.
///
/// Each vector entry also keeps the selection index of its frame (the profile entry it was
/// recorded with, for eq. 11), and the route keeps the RouteParams it was taught with.
///
/// Vectors are kept as 16-bit codes with a scale each (core::encodeChangeVector()). Storage per
/// selected frame is 16 + 20 bytes of profile plus 16 + 4 + 2·d + 4 bytes of vector and 2·g + 4
/// bytes of ground vector: 228 bytes at d = 50, g = 32, within the 256-byte budget up to
/// g = 46. reserve() allocates once; the append calls never allocate and refuse when the
/// capacity is used up.
///
/// Not thread-safe. Appends are real-time safe after reserve().
class Route {
 public:
  Route() = default;
  Route(const Route&) = delete;
  Route& operator=(const Route&) = delete;
  Route(Route&&) = default;
  Route& operator=(Route&&) = default;

  /// \brief Allocates room for \a max_frames selected frames of \a bins-value change vectors
  /// and \a ground_bins-value ground vectors (0: none) and empties the route. Not real-time
  /// safe.
  void reserve(std::size_t max_frames, int bins, int ground_bins = 0);
  /// \brief Empties the route, keeping its capacity.
  void clear();

  /// \brief Appends a profile entry. \return false when the capacity is used up.
  [[nodiscard]] bool appendProfile(double time_s, double distance_m, const msg::Pose2& pose,
                                   const msg::Twist& command);
  /// \brief Appends a change vector of bins() values and, when groundBins() > 0, the ground
  /// vector of groundBins() values, for the frame of the last profile entry (its selection
  /// index). \return false when full, mis-sized or without a profile entry.
  [[nodiscard]] bool appendVector(double time_s, double distance_m,
                                  std::span<const core::ChangeValue> vector,
                                  std::span<const core::ChangeValue> ground_vector = {});

  [[nodiscard]] std::size_t profileSize() const { return profile_distance_m_.size(); }
  [[nodiscard]] std::size_t vectorCount() const { return vector_distance_m_.size(); }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  [[nodiscard]] int bins() const { return bins_; }
  [[nodiscard]] int groundBins() const { return ground_bins_; }
  [[nodiscard]] bool empty() const { return profile_distance_m_.empty(); }
  /// \brief Travelled distance of the last profile entry, metres (0 when empty).
  [[nodiscard]] double length_m() const;
  /// \brief Bytes of storage per selected frame at the current d.
  [[nodiscard]] std::size_t bytesPerFrame() const;

  [[nodiscard]] std::span<const double> profileTime_s() const { return profile_time_s_; }
  [[nodiscard]] std::span<const double> profileDistance_m() const { return profile_distance_m_; }
  /// \brief Odometry pose of profile entry \a i.
  [[nodiscard]] msg::Pose2 pose(std::size_t i) const;
  /// \brief Operator command of profile entry \a i.
  [[nodiscard]] msg::Twist command(std::size_t i) const;

  /// \brief The vector table as the core estimator reads it (borrows this route's storage).
  [[nodiscard]] core::TeachRoute teachRoute() const;
  /// \brief Change vector \a i decoded into \a out (bins() values).
  void vector(std::size_t i, std::span<core::ChangeValue> out) const;
  /// \brief Ground vector \a i decoded into \a out (groundBins() values).
  void groundVector(std::size_t i, std::span<core::ChangeValue> out) const;
  [[nodiscard]] std::span<const double> vectorDistance_m() const { return vector_distance_m_; }
  /// \brief Per vector, the selection index (profile entry) of its frame.
  [[nodiscard]] std::span<const std::uint32_t> vectorSelectionIndex() const {
    return vector_selection_;
  }

  /// \brief The parameters the route was taught with (set by the recorder).
  [[nodiscard]] const RouteParams& params() const { return params_; }
  void setParams(const RouteParams& params) { params_ = params; }

 private:
  struct PoseCommand {  // 20 bytes per frame
    float x_m, y_m, theta_rad;
    float linear_mps, angular_radps;
  };
  std::size_t capacity_ = 0;
  RouteParams params_;
  int bins_ = 0;
  int ground_bins_ = 0;
  std::vector<double> profile_time_s_;
  std::vector<double> profile_distance_m_;
  std::vector<PoseCommand> profile_pose_command_;
  std::vector<double> vector_time_s_;
  std::vector<double> vector_distance_m_;
  std::vector<std::uint32_t> vector_selection_;
  std::vector<std::uint16_t> codes_;
  std::vector<float> scales_;
  std::vector<std::uint16_t> ground_codes_;
  std::vector<float> ground_scales_;
};

/// \brief Reads a route's profile by travelled distance, moving forward only.
///
/// at() interpolates the taught command and pose linearly between the profile entries around
/// \a distance_m; a cursor remembers where the last lookup ended, so a replay that moves forward
/// pays amortised O(1) per lookup, independent of the route length. Beyond the ends the first
/// or last entry is returned. Real-time safe. Not thread-safe.
class ProfileCursor {
 public:
  struct Sample {
    msg::Twist command;  ///< taught command at the distance
    msg::Pose2 pose;     ///< taught odometry pose at the distance
  };
  explicit ProfileCursor(const Route* route = nullptr) : route_(route) {}
  void reset(const Route* route) {
    route_ = route;
    index_ = 0;
  }
  /// \brief The taught sample at \a distance_m. The route must not be empty.
  [[nodiscard]] Sample at(double distance_m);

 private:
  const Route* route_;
  std::size_t index_ = 0;
};

}  // namespace divsnav::nav
