#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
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

/// \brief Largest d (change-vector bins) a RouteFrameRecord carries. The daemon hands frames
/// between threads as records and stores routes made of them, so its configuration and the
/// route store refuse a larger d (the paper's d = 50 fits with room to spare).
inline constexpr int kMaxRecordBins = 128;
/// \brief Largest g (ground-vector bins) a RouteFrameRecord carries; a larger g is refused as
/// for kMaxRecordBins (the default g = 32 fits).
inline constexpr int kMaxRecordGroundBins = 64;

/// \brief One selected frame of a Route exactly as the route stores it: its profile entry and,
/// when the frame has one, its vector entry (16-bit codes and scales, not decoded values).
///
/// Fixed size and trivially copyable, so it can cross threads through a lock-free ring and be
/// copied with memcpy. Route::record() makes one, Route::append() takes one; appending the
/// records of a route in order to an empty route rebuilds it bit for bit.
struct RouteFrameRecord {
  // The profile entry.
  double time_s = 0.0;      ///< since the teach start, seconds
  double distance_m = 0.0;  ///< travelled since the teach start, metres
  float x_m = 0.0f;         ///< odometry pose, metres (stored as float)
  float y_m = 0.0f;
  float theta_rad = 0.0f;
  float linear_mps = 0.0f;     ///< operator's command, m/s
  float angular_radps = 0.0f;  ///< operator's command, rad/s

  // The vector entry; the fields below are meaningful only when has_vector.
  bool has_vector = false;
  std::uint16_t bins = 0;             ///< d: codes used in \a codes
  std::uint16_t ground_bins = 0;      ///< g: codes used in \a ground_codes (0: none)
  std::uint32_t selection_index = 0;  ///< the profile entry of the vector (this frame's index)
  double vector_time_s = 0.0;
  double vector_distance_m = 0.0;
  float scale = 0.0f;         ///< change vector value = code · scale
  float ground_scale = 0.0f;  ///< ground vector value = code · ground_scale
  std::array<std::uint16_t, kMaxRecordBins> codes{};
  std::array<std::uint16_t, kMaxRecordGroundBins> ground_codes{};
};
static_assert(std::is_trivially_copyable_v<RouteFrameRecord>,
              "records cross threads by copy and must be trivially copyable");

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
/// selected frame is 16 + 20 + 4 bytes of profile (the last: the index of its vector entry)
/// plus 16 + 4 + 2·d + 4 bytes of vector and 2·g + 4 bytes of ground vector: 232 bytes at
/// d = 50, g = 32, within the 256-byte budget up to g = 44. reserve() allocates once; the append
/// calls never allocate and refuse when the capacity is used up.
///
/// Not thread-safe. Appends are real-time safe after reserve().
class Route {
 public:
  Route() = default;
  Route(const Route&) = delete;
  Route& operator=(const Route&) = delete;
  Route(Route&&) = default;
  Route& operator=(Route&&) = default;
  ~Route() = default;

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
  /// index). \return false when full, mis-sized, without a profile entry or when that entry
  /// has a vector already.
  [[nodiscard]] bool appendVector(double time_s, double distance_m,
                                  std::span<const core::ChangeValue> vector,
                                  std::span<const core::ChangeValue> ground_vector = {});
  /// \brief The frame of profile entry \a profile_index as stored (see RouteFrameRecord),
  /// O(1). Requires profile_index < profileSize() and recordable(). Real-time safe.
  [[nodiscard]] RouteFrameRecord record(std::size_t profile_index) const;
  /// \brief Appends a frame as stored: its profile entry and, when \a frame.has_vector, its
  /// vector entry with the codes and scales copied unchanged (no re-encoding).
  /// \return false, the route unchanged, when full, when the record's bins / ground_bins are
  /// not this route's, when !recordable(), or when its selection_index is not the index the
  /// new profile entry gets. Real-time safe after reserve().
  [[nodiscard]] bool append(const RouteFrameRecord& frame);
  /// \brief True when the route's d and g fit a RouteFrameRecord (kMaxRecordBins,
  /// kMaxRecordGroundBins).
  [[nodiscard]] bool recordable() const {
    return bins_ <= kMaxRecordBins && ground_bins_ <= kMaxRecordGroundBins;
  }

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
  /// \brief Index of the vector entry of profile entry \a profile_index, or -1 when that
  /// frame has none. O(1).
  [[nodiscard]] std::ptrdiff_t vectorIndexOf(std::size_t profile_index) const {
    const std::uint32_t v = profile_vector_[profile_index];
    return v == kNoVector ? -1 : static_cast<std::ptrdiff_t>(v);
  }
  /// \brief Per vector, the selection index (profile entry) of its frame.
  [[nodiscard]] std::span<const std::uint32_t> vectorSelectionIndex() const {
    return vector_selection_;
  }

  /// \brief The parameters the route was taught with (set by the recorder).
  [[nodiscard]] const RouteParams& params() const { return params_; }
  void setParams(const RouteParams& params) { params_ = params; }

 private:
  static constexpr std::uint32_t kNoVector = 0xffffffffU;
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
  std::vector<std::uint32_t> profile_vector_;  // per profile entry: its vector, or kNoVector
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
