#pragma once

// The route's start view and the check of a replay's start against it (issue 13: "start off the
// route, or refuse"). DiVS needs motion; a standing robot has no change vector. So the teach
// keeps one small grey picture of what the camera saw where it started, and a replay start
// compares the camera's current picture with it: the best horizontal shift (a heading offset)
// and how well the two agree there (a score). Pure: no I/O, no threads.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "divsnav/core/image_view.h"
#include "divsnav/core/param_info.h"

namespace divsnav::nav {

/// \brief Columns of a start view: uniform in azimuth across the camera's field of view.
inline constexpr int kStartViewWidth = 64;
/// \brief Rows of a start view: uniform in image rows.
inline constexpr int kStartViewHeight = 48;
inline constexpr std::size_t kStartViewPixels =
    static_cast<std::size_t>(kStartViewWidth) * static_cast<std::size_t>(kStartViewHeight);

/// \brief A downscaled grey picture of one camera frame (3 KB): kStartViewWidth columns that
/// each cover the same azimuth (hfov / kStartViewWidth; the pinhole's columns are remapped, so
/// that an in-place turn of the robot is a pure shift of columns), kStartViewHeight rows, each
/// pixel the mean of the camera pixels it covers. Trivially copyable (it goes through
/// pipeline::LatestSlot). A default one is empty (valid() false).
struct StartView {
  std::int64_t timestamp_ns = 0;  ///< capture time of the frame, ns (the clock of the daemon)
  double hfov_deg = 0.0;          ///< the field of view its columns span, degrees
  std::uint16_t width = 0;        ///< kStartViewWidth, or 0: empty
  std::uint16_t height = 0;       ///< kStartViewHeight, or 0: empty
  std::array<std::uint8_t, kStartViewPixels> pixels{};  ///< row-major, width × height

  [[nodiscard]] bool valid() const {
    return width == kStartViewWidth && height == kStartViewHeight && hfov_deg > 0.0;
  }
  [[nodiscard]] std::uint8_t at(int column, int row) const {
    return pixels[static_cast<std::size_t>(row) * kStartViewWidth +
                  static_cast<std::size_t>(column)];
  }
};

/// \brief Fills \a out with the start view of \a image, a frame of a centred pinhole camera of
/// horizontal field of view \a hfov_deg (degrees, in (0, 180)).
/// \return false (\a out untouched) when \a image is not valid, smaller than the view
/// (kStartViewWidth × kStartViewHeight) or \a hfov_deg is out of range. Real-time safe (no
/// allocation, lock or I/O); one pass over the frame (about 0.3 ms at 640 × 480).
[[nodiscard]] bool makeStartView(const core::ImageView& image, double hfov_deg,
                                 std::int64_t timestamp_ns, StartView& out);

/// \brief Most views medianStartView() combines.
inline constexpr std::size_t kMaxMedianViews = 15;
/// \brief Longest the start check may spend on its views after the first,
/// (views − 1) × view_interval, seconds: divsd's control thread answers nothing else meanwhile
/// (divsctl waits 5 s for a reply).
inline constexpr double kMaxExtraViewsWait_s = 3.0;

/// \brief The per-pixel median of \a views (an odd number, 1 … kMaxMedianViews, of one camera
/// standing still): what moves through some of them (a person walking past) is gone where it
/// covered fewer than half. \a out takes the field of view and the last view's timestamp.
/// \return false (\a out untouched) for an even or out-of-range count, or views that are not
/// all valid and of the same field of view. Real-time safe.
[[nodiscard]] bool medianStartView(std::span<const StartView> views, StartView& out);

/// \brief When a replay may start: how close the current view must be to the route's start view.
/// Each field is declared once here with its unit; forEachStartCheckParam() lists them.
struct StartCheckParams {
  /// Check the start view at `replay start` (false: start wherever the robot stands).
  bool enabled = true;
  /// Least match score (normalized cross-correlation of the two views' texture at their best
  /// shift) a start needs, −1 … 1. In the simulator's corridor, car park and entrance worlds,
  /// under the scenarios' replay light (tests/nav/test_start_view_sim.cpp): the start itself
  /// scores 0.98–1.0, the paper's grid starts (±10°, ±0.25 m, both at once) 0.896–0.977; 2 m
  /// aside 0.38–0.81, 3 m aside 0.39–0.67, facing back 0.28–0.76, turned 35° or more ≤ 0.37.
  double min_score = 0.85;
  /// Largest heading offset from the route's start a replay may start with, degrees: what the
  /// law steers out (the paper's grid starts within ±10°; continuous mode's heading target is
  /// bounded by control.max_heading_offset, the paper's manoeuvre by divs.heading_limit per step).
  double max_heading_deg = 20.0;
  /// Least match score at which the measured heading offset is handed to the drift filter
  /// (control.filter_start_heading), −1 … 1; also when a start below min_score is forced.
  /// Under the sweep's moving objects (tests/nav/test_start_view_sim.cpp) wrong peaks, 9–19°
  /// off, scored up to 0.31 and right ones from 0.25; from 0.35 on none was wrong.
  double heading_min_score = 0.35;
  /// The views are compared over shifts up to this heading either way, degrees; beyond it a
  /// view does not match. Larger than max_heading so that a larger offset is named as one; at
  /// most half the field of view (the views must share half their columns).
  double search_deg = 30.0;
  /// How long `replay start` waits for a camera frame taken after the request, seconds.
  double frame_wait_s = 1.0;
  /// Views the check compares as one when the first does not reach min_score: their
  /// per-pixel median (medianStartView()), an odd number; 1: the first view only. People
  /// walking through the view are gone where they covered fewer than half of them.
  int views = 5;
  /// Least time between two of those views, seconds (a person walking at 1.3 m/s crosses a
  /// metre of corridor in views × view_interval).
  double view_interval_s = 0.2;
};

/// \brief Calls visit(const core::ParamInfo&, bool&|double&) for every parameter of \a params,
/// in declaration order (const references when \a params is). The single list of the start
/// check's parameters (divsd's [start_check] table).
template <typename Params, typename Visitor>
void forEachStartCheckParam(Params& params, Visitor&& visit) {
  visit(core::ParamInfo::boolean("enabled",
                                 "check the camera's view against the route's start view before a "
                                 "replay"),
        params.enabled);
  visit(core::ParamInfo::real("min_score", "", -1.0, 1.0,
                              "least match score (normalized cross-correlation) of the views"),
        params.min_score);
  visit(core::ParamInfo::real("max_heading", "deg", 0.0, 90.0,
                              "largest heading offset from the route's start a replay starts with"),
        params.max_heading_deg);
  visit(core::ParamInfo::real("heading_min_score", "", -1.0, 1.0,
                              "least match score at which the drift filter takes the measured "
                              "heading"),
        params.heading_min_score);
  visit(core::ParamInfo::real("search", "deg", 1.0, 90.0,
                              "views compared over turns up to this either way (>= max_heading, "
                              "<= half the field of view)"),
        params.search_deg);
  visit(core::ParamInfo::real("frame_wait", "s", 0.05, 30.0,
                              "wait for a camera frame taken after the replay request"),
        params.frame_wait_s);
  visit(core::ParamInfo::integer("views", "", 1, static_cast<int>(kMaxMedianViews),
                                 "views compared as their per-pixel median when the first does "
                                 "not reach min_score (odd; 1: the first only)"),
        params.views);
  visit(core::ParamInfo::real("view_interval", "s", 0.0, 5.0, "least time between those views"),
        params.view_interval_s);
}

/// \brief Checks \a params alone and against the camera's field of view \a hfov_deg;
/// std::nullopt when valid, otherwise one sentence ("start_check.… …").
[[nodiscard]] std::optional<std::string> validate(const StartCheckParams& params, double hfov_deg);

/// \brief How the current view compares with the start view.
struct StartMatch {
  bool valid = false;  ///< false: no comparison was possible (see problem)
  /// Normalized cross-correlation at the best shift, −1 … 1 (1: the same picture).
  double score = 0.0;
  /// The best shift, start-view columns (sub-column), + = the current content sits to the
  /// right of where it sat in the start view (DESIGN.md §2's sign convention).
  double shift_columns = 0.0;
  /// The heading offset that shift means, degrees, + = the robot is turned left of the route's
  /// start heading.
  double heading_offset_deg = 0.0;
  /// Second-best score at least 3 columns from the best (how distinct the peak is).
  double runner_up_score = 0.0;
  const char* problem = nullptr;  ///< when not valid: a static sentence
};

/// \brief Compares \a current with the route's \a start view over shifts up to \a search_deg
/// either way: for every whole-column shift the Pearson correlation of the two views' pixels
/// where they overlap, the best one refined by a parabola through its neighbours.
/// Invalid (problem set) when either view is empty, their fields of view differ by more than
/// 0.5°, or either is nearly uniform (a blank or covered camera: its pixels' standard deviation
/// is below 2 grey levels). Not on the real-time path (about 0.4 ms at 30°); no allocation.
[[nodiscard]] StartMatch matchStartView(const StartView& start, const StartView& current,
                                        double search_deg);

/// \brief Whether the start check takes params.views − 1 more views after \a first and
/// compares their median with the start view instead: when params.views > 1 and \a first
/// did not reach min_score (or was no comparison).
[[nodiscard]] bool startCheckWantsMoreViews(const StartMatch& first,
                                            const StartCheckParams& params);

/// \brief The start check's verdict: std::nullopt when a replay may start from \a match, else
/// the one-line reason ("not at the route's start: the view matches at best 0.31 (needs 0.60)"
/// or "heading 35° off the route's start (at most 20°)").
[[nodiscard]] std::optional<std::string> startRefusal(const StartMatch& match,
                                                      const StartCheckParams& params);

/// \brief The heading offset of \a match the drift filter may take as its first reading,
/// radians (+ = turned left of the route's start): when the match is valid, scores at least
/// heading_min_score and lies within max_heading; std::nullopt otherwise. Independent of
/// startRefusal(): a start forced past a low score (a person in the view) still gives it.
[[nodiscard]] std::optional<double> startHeading_rad(const StartMatch& match,
                                                     const StartCheckParams& params);

}  // namespace divsnav::nav
