#include "divsnav/review/figures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string_view>

namespace divsnav::review {

std::string seriesColor(std::size_t i) {
  static constexpr std::array<std::string_view, 8> kPalette{
      "#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf", "#7f7f7f"};
  return std::string(kPalette[i % kPalette.size()]);
}

std::optional<SvgPlot> likelihoodPlot(const std::string& title,
                                      const std::vector<ShiftSample>& vectors,
                                      std::vector<double> selected_distance_m,
                                      std::vector<double> selected_shift) {
  int lo = std::numeric_limits<int>::max();
  int hi = std::numeric_limits<int>::min();
  double d_min = std::numeric_limits<double>::infinity();
  double d_max = -d_min;
  std::size_t used = 0;
  for (const ShiftSample& v : vectors) {
    if (!v.values.empty() && std::isfinite(v.distance_m)) {
      lo = std::min(lo, v.first_index);
      hi = std::max(hi, v.first_index + static_cast<int>(v.values.size()) - 1);
      d_min = std::min(d_min, v.distance_m);
      d_max = std::max(d_max, v.distance_m);
      ++used;
    }
  }
  if (used == 0) {
    return std::nullopt;
  }
  if (!(d_max > d_min)) {
    d_max = d_min + 1.0;  // one place: a one-metre-wide map
  }
  // Columns are distance bins (at most kMaxColumns: the image stays a few hundred kB).
  constexpr std::size_t kMaxColumns = 1200;
  const int rows = hi - lo + 1;
  const auto columns = static_cast<int>(std::min(kMaxColumns, used));
  const auto at = [columns](int row, int column) {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(columns) +
           static_cast<std::size_t>(column);
  };
  std::vector<float> sum(static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns), 0.0F);
  std::vector<int> count(static_cast<std::size_t>(columns), 0);
  for (const ShiftSample& v : vectors) {
    if (v.values.empty() || !std::isfinite(v.distance_m)) {
      continue;
    }
    const int c = std::clamp(static_cast<int>((v.distance_m - d_min) / (d_max - d_min) * columns),
                             0, columns - 1);
    float vmin = std::numeric_limits<float>::infinity();
    float vmax = -vmin;
    for (const float f : v.values) {
      if (std::isfinite(f)) {
        vmin = std::min(vmin, f);
        vmax = std::max(vmax, f);
      }
    }
    const float span = vmax > vmin ? vmax - vmin : 1.0F;
    for (std::size_t i = 0; i < v.values.size(); ++i) {
      const int row = hi - (v.first_index + static_cast<int>(i));  // row 0: the largest shift
      const float f = v.values[i];
      sum[at(row, c)] += std::isfinite(f) && vmax > vmin ? (f - vmin) / span : 0.0F;
    }
    ++count[static_cast<std::size_t>(c)];
  }
  HeatMap map;
  map.rows = rows;
  map.columns = columns;
  map.x = {d_min, d_max};
  map.y = {lo - 0.5, hi + 0.5};
  map.values.assign(sum.size(), 0.0F);
  int previous = -1;
  for (int c = 0; c < columns; ++c) {
    const int source = count[static_cast<std::size_t>(c)] > 0 ? c : previous;
    if (source < 0) {
      continue;
    }
    previous = source;
    const auto n = static_cast<float>(count[static_cast<std::size_t>(source)]);
    for (int r = 0; r < rows; ++r) {
      map.values[at(r, c)] = sum[at(r, source)] / n;
    }
  }
  SvgPlot p(PlotFrame{720, 360, 64, 16, 28, 44, title, "replay distance (m)",
                      "shift s (columns, + = left)"});
  p.setXRange(map.x);
  p.setYRange(map.y);
  p.setHeatMap(std::move(map));
  p.addLine("", selected_distance_m, selected_shift, "#e00", 1.0);
  p.addPoints("selected shift", std::move(selected_distance_m), std::move(selected_shift), "#e00",
              1.4);
  return p;
}

}  // namespace divsnav::review
