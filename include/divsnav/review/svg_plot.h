#pragma once

// A small SVG plot writer for the review report: one figure with a rectangular plot area,
// linear x and y axes with "nice" ticks (1, 2, 5 × 10^k), axis labels with their units, a
// legend, and line, point, bar and gray-level heat-map layers. The output is one
// self-contained <svg> element (no external references: a heat map is an inline PNG).

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace divsnav::review {

/// \brief A closed interval of data values on one axis.
struct AxisRange {
  double min = 0.0;
  double max = 1.0;
};

/// \brief The figure's size and margins, in SVG pixels, and its texts.
struct PlotFrame {
  int width_px = 640;
  int height_px = 360;
  int margin_left_px = 64;
  int margin_right_px = 16;
  int margin_top_px = 28;
  int margin_bottom_px = 48;
  std::string title;
  std::string x_label;  ///< with its unit, e.g. "replay distance (m)"
  std::string y_label;
};

/// \brief A gray-level image drawn over a rectangle of data coordinates: row 0 at y_max (top),
/// values 0 (black) … 1 (white), row-major, rows × columns.
struct HeatMap {
  AxisRange x;
  AxisRange y;
  int rows = 0;
  int columns = 0;
  std::vector<float> values;
};

/// \brief "Nice" tick values covering \a range with about \a target_count ticks (steps of
/// 1, 2 or 5 × 10^k), every one inside the range.
[[nodiscard]] std::vector<double> niceTicks(AxisRange range, int target_count);

/// \brief \a range widened outwards to the nearest multiples of its nice tick step, and a
/// degenerate (empty or zero-width) range made one unit wide around its value.
[[nodiscard]] AxisRange niceRange(AxisRange range, int target_count);

/// \brief One figure. The axis ranges are the data's (widened to nice ticks) unless set; with
/// setEqualAspect() one unit is as long on both axes. Points closer than half a pixel to the
/// last drawn one are not drawn (a run's last point always is), so long series stay small.
///
/// States: building (add layers, set ranges and options, in any order) → render(), any number
/// of times, each with the state at that call. Not real-time safe (allocates). Not thread-safe;
/// copyable.
class SvgPlot {
 public:
  explicit SvgPlot(PlotFrame frame);

  /// \brief A polyline through (x[i], y[i]); non-finite points break the line.
  void addLine(std::string label, std::vector<double> x, std::vector<double> y, std::string color,
               double width_px = 1.5, bool dashed = false);
  /// \brief A circle of \a radius_px at each (x[i], y[i]).
  void addPoints(std::string label, std::vector<double> x, std::vector<double> y, std::string color,
                 double radius_px = 2.0);
  /// \brief A filled rectangle x0..x1 × y0..y1 in data coordinates, with a tooltip title.
  void addBar(double x0, double x1, double y0, double y1, std::string color, std::string title);
  /// \brief A legend entry without data (e.g. for bars of one color).
  void addLegendEntry(std::string label, std::string color);
  /// \brief The heat map under every other layer (one per figure; a second replaces it).
  void setHeatMap(HeatMap map);

  void setXRange(AxisRange range);
  void setYRange(AxisRange range);
  /// \brief Labels at given y values instead of numeric ticks (e.g. a timeline's rows).
  void setYCategories(std::vector<std::pair<double, std::string>> categories);
  void setEqualAspect(bool equal);

  /// \brief The ranges render() uses (data ranges widened to nice ticks, or those set).
  [[nodiscard]] AxisRange xRange() const;
  [[nodiscard]] AxisRange yRange() const;
  /// \brief Data → SVG pixel coordinates (x right, y down) with the ranges above.
  [[nodiscard]] double pixelX(double x) const;
  [[nodiscard]] double pixelY(double y) const;

  /// \brief The figure as an <svg> element with the given id attribute.
  [[nodiscard]] std::string render(const std::string& id) const;

 private:
  struct Layer {
    enum class Kind : std::uint8_t { kLine, kPoints, kBar };
    Kind kind = Kind::kLine;
    std::string label;
    std::vector<double> x;
    std::vector<double> y;
    std::string color;
    double size_px = 1.5;
    bool dashed = false;
  };
  [[nodiscard]] std::pair<AxisRange, AxisRange> ranges() const;

  PlotFrame frame_;
  std::vector<Layer> layers_;
  std::vector<std::pair<std::string, std::string>> legend_;
  std::optional<HeatMap> heat_map_;
  std::optional<AxisRange> x_range_;
  std::optional<AxisRange> y_range_;
  std::vector<std::pair<double, std::string>> y_categories_;
  bool equal_aspect_ = false;
};

/// \brief Escapes &, <, >, " for XML text and attributes.
[[nodiscard]] std::string escapeXml(const std::string& text);
/// \brief An 8-bit gray PNG of \a rows × \a columns values 0..1 (row-major; clamped, non-finite
/// as 0), empty when the sizes do not match.
[[nodiscard]] std::vector<std::uint8_t> encodeGrayPng(const std::vector<float>& values, int rows,
                                                      int columns);

}  // namespace divsnav::review
