#include "divsnav/review/svg_plot.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <system_error>

#include "divsnav/log/base64.h"

namespace divsnav::review {
namespace {

double niceStep(double raw) {
  if (!(raw > 0.0) || !std::isfinite(raw)) {
    return 1.0;
  }
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double fraction = raw / magnitude;
  double nice = 10.0;
  if (fraction <= 1.0 + 1e-9) {
    nice = 1.0;
  } else if (fraction <= 2.0 + 1e-9) {
    nice = 2.0;
  } else if (fraction <= 5.0 + 1e-9) {
    nice = 5.0;
  }
  return nice * magnitude;
}

AxisRange widenDegenerate(AxisRange r) {
  if (!std::isfinite(r.min) || !std::isfinite(r.max)) {
    return {0.0, 1.0};
  }
  if (!(r.max > r.min)) {
    return {r.min - 0.5, r.max + 0.5};
  }
  return r;
}

std::string fmt(double v, int decimals) {
  // printf's %.*f, which std::to_chars with a precision is specified to equal.
  std::array<char, 400> buf{};
  const std::to_chars_result r =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
  std::string s(buf.data(), r.ec == std::errc{} ? r.ptr : buf.data());
  if (s == "-0" || s.rfind("-0.", 0) == 0) {
    // "-0.00" → "0.00": a tick at zero never shows a sign.
    bool zero = true;
    for (char c : s.substr(1)) {
      zero = zero && (c == '0' || c == '.');
    }
    if (zero) {
      s.erase(0, 1);
    }
  }
  return s;
}

std::string px(double v) {
  return fmt(v, 2);
}

/// Points closer than this to the last drawn one (in x and y) are not drawn: a long log's
/// figures stay small and look the same.
constexpr double kMinStepPx = 0.5;

int decimalsFor(double step) {
  return std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
}

void appendU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 24));
  out.push_back(static_cast<std::uint8_t>(v >> 16));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}

void appendChunk(std::vector<std::uint8_t>& out, const char type[4],
                 const std::vector<std::uint8_t>& data) {
  appendU32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  const uLong crc = crc32(0L, out.data() + start, static_cast<uInt>(out.size() - start));
  appendU32(out, static_cast<std::uint32_t>(crc));
}

}  // namespace

std::vector<double> niceTicks(AxisRange range, int target_count) {
  const AxisRange r = widenDegenerate(range);
  const double step = niceStep((r.max - r.min) / std::max(1, target_count));
  std::vector<double> ticks;
  const double eps = step * 1e-6;
  const double first = std::ceil((r.min - eps) / step);
  for (int i = 0;; ++i) {
    const double k = first + static_cast<double>(i);  // exact: integer-valued doubles
    if (!(k * step <= r.max + eps)) {                 // also ends on NaN
      break;
    }
    ticks.push_back(k * step + 0.0);  // -0 → +0
    if (ticks.size() > 1000) {
      break;
    }
  }
  return ticks;
}

AxisRange niceRange(AxisRange range, int target_count) {
  const AxisRange r = widenDegenerate(range);
  const double step = niceStep((r.max - r.min) / std::max(1, target_count));
  const double eps = step * 1e-6;
  return {std::floor((r.min + eps) / step) * step, std::ceil((r.max - eps) / step) * step};
}

SvgPlot::SvgPlot(PlotFrame frame) : frame_(std::move(frame)) {}

void SvgPlot::addLine(std::string label, std::vector<double> x, std::vector<double> y,
                      std::string color, double width_px, bool dashed) {
  if (!label.empty()) {
    legend_.emplace_back(label, color);
  }
  layers_.push_back(Layer{Layer::Kind::kLine, std::move(label), std::move(x), std::move(y),
                          std::move(color), width_px, dashed});
}

void SvgPlot::addPoints(std::string label, std::vector<double> x, std::vector<double> y,
                        std::string color, double radius_px) {
  if (!label.empty()) {
    legend_.emplace_back(label, color);
  }
  layers_.push_back(Layer{Layer::Kind::kPoints, std::move(label), std::move(x), std::move(y),
                          std::move(color), radius_px, false});
}

void SvgPlot::addBar(double x0, double x1, double y0, double y1, std::string color,
                     std::string title) {
  layers_.push_back(
      Layer{Layer::Kind::kBar, std::move(title), {x0, x1}, {y0, y1}, std::move(color), 0.0, false});
}

void SvgPlot::addLegendEntry(std::string label, std::string color) {
  legend_.emplace_back(std::move(label), std::move(color));
}

void SvgPlot::setHeatMap(HeatMap map) {
  heat_map_ = std::move(map);
}
void SvgPlot::setXRange(AxisRange range) {
  x_range_ = range;
}
void SvgPlot::setYRange(AxisRange range) {
  y_range_ = range;
}
void SvgPlot::setYCategories(std::vector<std::pair<double, std::string>> categories) {
  y_categories_ = std::move(categories);
}
void SvgPlot::setEqualAspect(bool equal) {
  equal_aspect_ = equal;
}

std::pair<AxisRange, AxisRange> SvgPlot::ranges() const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  AxisRange dx{kInf, -kInf};
  AxisRange dy{kInf, -kInf};
  auto take = [](AxisRange& r, double v) {
    if (std::isfinite(v)) {
      r.min = std::min(r.min, v);
      r.max = std::max(r.max, v);
    }
  };
  for (const Layer& layer : layers_) {
    for (std::size_t i = 0; i < layer.x.size() && i < layer.y.size(); ++i) {
      if (std::isfinite(layer.x[i]) && std::isfinite(layer.y[i])) {
        take(dx, layer.x[i]);
        take(dy, layer.y[i]);
      }
    }
  }
  if (heat_map_) {
    take(dx, heat_map_->x.min);
    take(dx, heat_map_->x.max);
    take(dy, heat_map_->y.min);
    take(dy, heat_map_->y.max);
  }
  AxisRange xr = x_range_ ? *x_range_ : niceRange(dx, 6);
  AxisRange yr = y_range_ ? *y_range_ : niceRange(dy, 5);
  if (equal_aspect_) {
    const double w = frame_.width_px - frame_.margin_left_px - frame_.margin_right_px;
    const double h = frame_.height_px - frame_.margin_top_px - frame_.margin_bottom_px;
    const double per_px = std::max((xr.max - xr.min) / w, (yr.max - yr.min) / h);
    const double xc = 0.5 * (xr.min + xr.max);
    const double yc = 0.5 * (yr.min + yr.max);
    xr = {xc - 0.5 * per_px * w, xc + 0.5 * per_px * w};
    yr = {yc - 0.5 * per_px * h, yc + 0.5 * per_px * h};
  }
  return {xr, yr};
}

AxisRange SvgPlot::xRange() const {
  return ranges().first;
}
AxisRange SvgPlot::yRange() const {
  return ranges().second;
}

double SvgPlot::pixelX(double x) const {
  const AxisRange r = xRange();
  const double w = frame_.width_px - frame_.margin_left_px - frame_.margin_right_px;
  return frame_.margin_left_px + (x - r.min) / (r.max - r.min) * w;
}

double SvgPlot::pixelY(double y) const {
  const AxisRange r = yRange();
  const double h = frame_.height_px - frame_.margin_top_px - frame_.margin_bottom_px;
  return frame_.margin_top_px + (r.max - y) / (r.max - r.min) * h;
}

std::string SvgPlot::render(const std::string& id) const {
  // Named copies, not a structured binding: lambdas capture these (clang 14 cannot capture
  // a structured binding, so clang-tidy could not parse this file).
  const std::pair<AxisRange, AxisRange> both = ranges();
  const AxisRange xr = both.first;
  const AxisRange yr = both.second;
  const double left = frame_.margin_left_px;
  const double top = frame_.margin_top_px;
  const double right = frame_.width_px - frame_.margin_right_px;
  const double bottom = frame_.height_px - frame_.margin_bottom_px;
  const auto mapX = [&](double x) {
    return left + (x - xr.min) / (xr.max - xr.min) * (right - left);
  };
  const auto mapY = [&](double y) {
    return top + (yr.max - y) / (yr.max - yr.min) * (bottom - top);
  };
  const std::string clip = id + "-clip";

  std::string s;
  s += R"(<svg xmlns="http://www.w3.org/2000/svg" id=")" + escapeXml(id) + "\" width=\"" +
       std::to_string(frame_.width_px) + "\" height=\"" + std::to_string(frame_.height_px) +
       "\" viewBox=\"0 0 " + std::to_string(frame_.width_px) + " " +
       std::to_string(frame_.height_px) + "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  s += "<defs><clipPath id=\"" + clip + "\"><rect x=\"" + px(left) + "\" y=\"" + px(top) +
       "\" width=\"" + px(right - left) + "\" height=\"" + px(bottom - top) +
       "\"/></clipPath></defs>\n";
  s += R"(<rect x="0" y="0" width=")" + std::to_string(frame_.width_px) + "\" height=\"" +
       std::to_string(frame_.height_px) + "\" fill=\"white\"/>\n";
  if (!frame_.title.empty()) {
    s += "<text x=\"" + px(0.5 * frame_.width_px) + R"(" y="16" text-anchor="middle" )" +
         R"(font-size="13" font-weight="bold">)" + escapeXml(frame_.title) + "</text>\n";
  }
  // Grid and ticks.
  const std::vector<double> xt = niceTicks(xr, 6);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  s += "<g class=\"ticks\" stroke=\"#ddd\">\n";
  for (double t : xt) {
    s += "<line x1=\"" + px(mapX(t)) + "\" y1=\"" + px(top) + "\" x2=\"" + px(mapX(t)) +
         "\" y2=\"" + px(bottom) + "\"/>\n";
  }
  std::vector<std::pair<double, std::string>> ylabels = y_categories_;
  if (ylabels.empty()) {
    const std::vector<double> yt = niceTicks(yr, 5);
    const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
    for (double t : yt) {
      ylabels.emplace_back(t, fmt(t, decimalsFor(ystep)));
    }
  }
  for (const auto& [t, label] : ylabels) {
    s += "<line x1=\"" + px(left) + "\" y1=\"" + px(mapY(t)) + "\" x2=\"" + px(right) + "\" y2=\"" +
         px(mapY(t)) + "\"/>\n";
  }
  s += "</g>\n<g class=\"tick-labels\" fill=\"#333\">\n";
  for (double t : xt) {
    s += "<text x=\"" + px(mapX(t)) + "\" y=\"" + px(bottom + 14) + R"(" text-anchor="middle">)" +
         fmt(t, decimalsFor(xstep)) + "</text>\n";
  }
  for (const auto& [t, label] : ylabels) {
    s += "<text x=\"" + px(left - 5) + "\" y=\"" + px(mapY(t) + 4) + R"(" text-anchor="end">)" +
         escapeXml(label) + "</text>\n";
  }
  s += "</g>\n";
  // Data layers, clipped to the plot area.
  s += R"(<g class="data" clip-path="url(#)" + clip + ")\">\n";
  if (heat_map_ && heat_map_->rows > 0 && heat_map_->columns > 0) {
    const std::vector<std::uint8_t> png =
        encodeGrayPng(heat_map_->values, heat_map_->rows, heat_map_->columns);
    if (!png.empty()) {
      const double x0 = mapX(heat_map_->x.min);
      const double x1 = mapX(heat_map_->x.max);
      const double y0 = mapY(heat_map_->y.max);
      const double y1 = mapY(heat_map_->y.min);
      s += R"(<image class="heat-map" x=")" + px(x0) + "\" y=\"" + px(y0) + "\" width=\"" +
           px(x1 - x0) + "\" height=\"" + px(y1 - y0) +
           "\" preserveAspectRatio=\"none\" style=\"image-rendering:pixelated\" "
           "href=\"data:image/png;base64," +
           log::encodeBase64(png.data(), png.size()) + "\"/>\n";
    }
  }
  for (const Layer& layer : layers_) {
    switch (layer.kind) {
      case Layer::Kind::kBar: {
        const double x0 = mapX(std::min(layer.x[0], layer.x[1]));
        const double x1 = mapX(std::max(layer.x[0], layer.x[1]));
        const double y0 = mapY(std::max(layer.y[0], layer.y[1]));
        const double y1 = mapY(std::min(layer.y[0], layer.y[1]));
        s += "<rect x=\"" + px(x0) + "\" y=\"" + px(y0) + "\" width=\"" +
             px(std::max(0.5, x1 - x0)) + "\" height=\"" + px(y1 - y0) + "\" fill=\"" +
             escapeXml(layer.color) + "\"><title>" + escapeXml(layer.label) + "</title></rect>\n";
        break;
      }
      case Layer::Kind::kPoints: {
        s += "<g fill=\"" + escapeXml(layer.color) + "\">";
        double last_x = std::numeric_limits<double>::quiet_NaN();
        double last_y = std::numeric_limits<double>::quiet_NaN();
        for (std::size_t i = 0; i < layer.x.size() && i < layer.y.size(); ++i) {
          if (std::isfinite(layer.x[i]) && std::isfinite(layer.y[i])) {
            const double cx = mapX(layer.x[i]);
            const double cy = mapY(layer.y[i]);
            if (std::abs(cx - last_x) < kMinStepPx && std::abs(cy - last_y) < kMinStepPx) {
              continue;  // on the previous circle's pixel
            }
            last_x = cx;
            last_y = cy;
            s += "<circle cx=\"" + px(cx) + "\" cy=\"" + px(cy) + "\" r=\"" + px(layer.size_px) +
                 "\"/>";
          }
        }
        s += "</g>\n";
        break;
      }
      case Layer::Kind::kLine: {
        std::string points;
        double last_x = std::numeric_limits<double>::quiet_NaN();
        double last_y = std::numeric_limits<double>::quiet_NaN();
        std::string pending;  // a skipped point, emitted when the run ends
        auto flush = [&] {
          if (!pending.empty()) {
            points += ' ' + pending;
            pending.clear();
          }
          last_x = std::numeric_limits<double>::quiet_NaN();
          last_y = std::numeric_limits<double>::quiet_NaN();
          if (!points.empty()) {
            s += R"(<polyline fill="none" stroke=")" + escapeXml(layer.color) +
                 "\" stroke-width=\"" + px(layer.size_px) + "\"" +
                 (layer.dashed ? " stroke-dasharray=\"5,3\"" : "") + " points=\"" + points +
                 "\"/>\n";
            points.clear();
          }
        };
        for (std::size_t i = 0; i < layer.x.size() && i < layer.y.size(); ++i) {
          if (!std::isfinite(layer.x[i]) || !std::isfinite(layer.y[i])) {
            flush();
            continue;
          }
          const double lx = mapX(layer.x[i]);
          const double ly = mapY(layer.y[i]);
          if (std::abs(lx - last_x) < kMinStepPx && std::abs(ly - last_y) < kMinStepPx) {
            pending = px(lx) + "," + px(ly);  // within a pixel of the last vertex: drawn only
            continue;                         // when it ends the run
          }
          pending.clear();
          last_x = lx;
          last_y = ly;
          if (!points.empty()) {
            points += ' ';
          }
          points += px(lx) + "," + px(ly);
        }
        flush();
        break;
      }
    }
  }
  s += "</g>\n";
  s += "<rect x=\"" + px(left) + "\" y=\"" + px(top) + "\" width=\"" + px(right - left) +
       "\" height=\"" + px(bottom - top) + "\" fill=\"none\" stroke=\"#333\"/>\n";
  // Axis labels.
  s += "<text x=\"" + px(0.5 * (left + right)) + "\" y=\"" + px(frame_.height_px - 10.0) +
       R"(" text-anchor="middle">)" + escapeXml(frame_.x_label) + "</text>\n";
  s += "<text transform=\"translate(14," + px(0.5 * (top + bottom)) +
       ") rotate(-90)\" text-anchor=\"middle\">" + escapeXml(frame_.y_label) + "</text>\n";
  // Legend, top right inside the plot area.
  if (!legend_.empty()) {
    std::size_t longest = 0;
    for (const auto& entry : legend_) {
      longest = std::max(longest, entry.first.size());
    }
    const double lw = 28.0 + 6.2 * static_cast<double>(longest);
    const double lx = right - lw - 6.0;
    double ly = top + 6.0;
    s += R"(<g class="legend"><rect x=")" + px(lx) + "\" y=\"" + px(ly) + "\" width=\"" + px(lw) +
         "\" height=\"" + px(6.0 + 15.0 * static_cast<double>(legend_.size())) +
         "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#999\"/>\n";
    for (const auto& [label, color] : legend_) {
      ly += 15.0;
      s += "<rect x=\"" + px(lx + 5) + "\" y=\"" + px(ly - 8) + R"(" width="14" height="6" )" +
           "fill=\"" + escapeXml(color) + "\"/><text x=\"" + px(lx + 23) + "\" y=\"" + px(ly) +
           "\">" + escapeXml(label) + "</text>\n";
    }
    s += "</g>\n";
  }
  s += "</svg>\n";
  return s;
}

std::string escapeXml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::vector<std::uint8_t> encodeGrayPng(const std::vector<float>& values, int rows, int columns) {
  if (rows <= 0 || columns <= 0 ||
      values.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns)) {
    return {};
  }
  std::vector<std::uint8_t> raw;
  raw.reserve(static_cast<std::size_t>(rows) * (static_cast<std::size_t>(columns) + 1));
  for (int r = 0; r < rows; ++r) {
    raw.push_back(0);  // filter: none
    for (int c = 0; c < columns; ++c) {
      const float v = values[static_cast<std::size_t>(r) * static_cast<std::size_t>(columns) +
                             static_cast<std::size_t>(c)];
      const float clamped = std::isfinite(v) ? std::clamp(v, 0.0F, 1.0F) : 0.0F;
      raw.push_back(static_cast<std::uint8_t>(std::lround(clamped * 255.0F)));
    }
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> packed(packed_size);
  if (compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), 6) !=
      Z_OK) {
    return {};
  }
  packed.resize(packed_size);
  std::vector<std::uint8_t> png{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> ihdr;
  appendU32(ihdr, static_cast<std::uint32_t>(columns));
  appendU32(ihdr, static_cast<std::uint32_t>(rows));
  ihdr.insert(ihdr.end(), {8, 0, 0, 0, 0});  // 8-bit gray, deflate, no filter, no interlace
  appendChunk(png, "IHDR", ihdr);
  appendChunk(png, "IDAT", packed);
  appendChunk(png, "IEND", {});
  return png;
}

}  // namespace divsnav::review
