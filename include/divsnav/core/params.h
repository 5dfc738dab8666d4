#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "divsnav/core/param_info.h"

namespace divsnav::core {

/// \brief Region of the difference image whose histogram feeds Otsu's method (eq. 5).
enum class OtsuRegion {
  kFull,   ///< the whole image (the paper)
  kUpper,  ///< rows 0 … ⌊m/2⌋−1, the rows the change vector uses (Cight)
};

/// \brief How a definite shift is chosen from a shift vector (Fig. 5).
enum class ShiftSelection {
  kHillClimb,  ///< argmax after a time zero, then hill climbing from the previous estimate
  kArgmax,     ///< argmax of every shift vector
};

/// \brief How a replay frame is paired with a teach frame (eqs. 11–13).
enum class CorrespondenceMode {
  kDistance,  ///< eq. 13: closest travelled distance since the start of the step
  kTime,      ///< eq. 12: closest time since the start of the step
  kIndex,     ///< eq. 11: the same selection index
  kVisual,    ///< beyond the paper: the teach vector near the expected position whose
              ///< shift vector peaks highest — the change vectors correct the odometry
};

/// \brief Every parameter of the DiVS method, with the paper's defaults.
///
/// Each field is declared once here with its unit; forEachParam() lists them with their
/// names, ranges and descriptions for validation, tools and configuration files.
struct DivsParams {
  int window_frames = 25;               ///< w: binary images averaged into a change image
  int bins = 50;                        ///< d: column bins of the change vector
  int correlation_window = 5;           ///< e: length of the WINC correlation window, bins
  double selection_distance_m = 0.015;  ///< q: travelled distance between selected frames
  int downscale = 1;                    ///< integer box downscale before differencing
  OtsuRegion otsu_region = OtsuRegion::kFull;
  ShiftSelection selection = ShiftSelection::kHillClimb;
  CorrespondenceMode correspondence = CorrespondenceMode::kDistance;
  int visual_window_vectors = 10;            ///< teach vectors searched past the last visual match
  double heading_gain_deg_per_column = 1.0;  ///< g_θ of eq. 15
  double heading_limit_deg = 10.0;           ///< clip of eq. 15
  double lateral_gain_m_per_column = 0.01;   ///< g_y of eq. 16
  double lateral_limit_m = 0.5;              ///< clip of eq. 16
};

/// \brief Spellings of the enumerations in configuration files and tools, indexed by the
/// enumerator's value (toString()/fromString() and the descriptors use these).
inline constexpr std::array<std::string_view, 2> kOtsuRegionNames = {"full", "upper"};
inline constexpr std::array<std::string_view, 2> kShiftSelectionNames = {"hill_climb", "argmax"};
inline constexpr std::array<std::string_view, 4> kCorrespondenceModeNames = {"distance", "time",
                                                                             "index", "visual"};

/// \brief Calls \a visit once per parameter of \a params, in declaration order.
///
/// \a visit is called as visit(const ParamInfo&, int&|double&|Enum&), the reference const when
/// \a params is. This is the single list of the method's parameters.
template <typename Params, typename Visitor>
void forEachParam(Params& params, Visitor&& visit) {
  visit(ParamInfo::integer("w", "frames", 1, 255,
                           "binary images averaged into a change image (eq. 6)"),
        params.window_frames);
  visit(ParamInfo::integer("d", "bins", 2, 4096, "column bins of the change vector (eq. 8)"),
        params.bins);
  visit(ParamInfo::integer("e", "bins", 2, 4095, "WINC correlation window length (eq. 9), e < d"),
        params.correlation_window);
  visit(
      ParamInfo::real("q", "m", 1e-4, 10.0, "travelled distance between selected frames (eq. 14)"),
      params.selection_distance_m);
  visit(
      ParamInfo::integer("downscale", "factor", 1, 16, "integer box downscale before differencing"),
      params.downscale);
  visit(ParamInfo::enumeration("otsu_region", kOtsuRegionNames,
                               "difference histogram region for Otsu"),
        params.otsu_region);
  visit(ParamInfo::enumeration("selection", kShiftSelectionNames, "shift selection"),
        params.selection);
  visit(ParamInfo::enumeration("correspondence", kCorrespondenceModeNames, "teach/replay pairing"),
        params.correspondence);
  visit(ParamInfo::integer("visual_window", "vectors", 1, 1000,
                           "teach vectors searched each side of the expected position (visual)"),
        params.visual_window_vectors);
  visit(ParamInfo::real("heading_gain", "deg/column", 1e-6, 90.0, "g_theta of eq. 15"),
        params.heading_gain_deg_per_column);
  visit(ParamInfo::real("heading_limit", "deg", 1e-6, 90.0, "heading drift clip of eq. 15"),
        params.heading_limit_deg);
  visit(ParamInfo::real("lateral_gain", "m/column", 1e-6, 10.0, "g_y of eq. 16"),
        params.lateral_gain_m_per_column);
  visit(ParamInfo::real("lateral_limit", "m", 1e-6, 10.0, "lateral drift clip of eq. 16"),
        params.lateral_limit_m);
}

/// \brief Checks \a params for impossible values.
/// \return std::nullopt when valid, otherwise one sentence naming the parameter and the rule.
[[nodiscard]] std::optional<std::string> validate(const DivsParams& params);

/// \brief Most image rows (after downscale) a DivsStream takes: its per-column counts of B are
/// 16-bit. V4L2 frames are at most 16 384 rows.
inline constexpr int kMaxImageRows = 65535;

/// \brief Checks that \a params can run on frames of \a width × \a height pixels.
/// \return std::nullopt when they can, otherwise one sentence saying why not.
[[nodiscard]] std::optional<std::string> validateForImage(const DivsParams& params, int width,
                                                          int height);

/// \brief Spelling of an enumerated value as used in configuration files and tools.
[[nodiscard]] std::string_view toString(OtsuRegion value);
[[nodiscard]] std::string_view toString(ShiftSelection value);
[[nodiscard]] std::string_view toString(CorrespondenceMode value);

/// \brief Parses the spelling of an enumerated value; false when \a text names none.
[[nodiscard]] bool fromString(std::string_view text, OtsuRegion& value);
[[nodiscard]] bool fromString(std::string_view text, ShiftSelection& value);
[[nodiscard]] bool fromString(std::string_view text, CorrespondenceMode& value);

}  // namespace divsnav::core
