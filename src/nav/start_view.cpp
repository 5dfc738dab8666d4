#include "divsnav/nav/start_view.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <system_error>
#include <type_traits>

namespace divsnav::nav {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerDeg = kPi / 180.0;
constexpr double kMinStd_grey = 2.0;  // below: a blank or covered camera
constexpr double kMaxHfovMismatch_deg = 0.5;
constexpr int kRunnerUpDistance_columns = 3;
// The texture the views are compared by: each cell's 3×3 mean less its 17×17 mean (a band-pass:
// the 3×3 blur spares it sub-column misalignment, the 17×17 mean takes out the layout's slow
// shading that places alike share — a corridor ahead or behind, a car park from 2 m aside).
// Calibrated on the simulator's worlds (tests/nav/test_start_view_sim.cpp): the widest gap
// between the starts that must pass and the placements that must not.
constexpr int kDetailInnerRadius = 1;
constexpr int kDetailOuterRadius = 8;
// Rows compared: the upper 30 of 48 (down to 1/4 of the half-height below the horizon of a
// level camera); the floor just ahead of the robot, which a sideways offset moves most,
// is left out.
constexpr int kCompareRows = 30;

double viewStd(const StartView& view) {
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const std::uint8_t p : view.pixels) {
    sum += p;
    sum_sq += static_cast<double>(p) * p;
  }
  const auto n = static_cast<double>(view.pixels.size());
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
}

using Detail = std::array<float, kStartViewPixels>;

/// \a view less its local mean (the box of ±kDetailRadius cells, clipped at the borders): the
/// texture without the layout's slow shading, which places alike (a corridor ahead or behind,
/// one or six metres on) share.
float boxMean(const StartView& view, int c, int row, int radius) {
  int sum = 0;
  int n = 0;
  for (int r = std::max(0, row - radius); r <= std::min(kStartViewHeight - 1, row + radius); ++r) {
    for (int k = std::max(0, c - radius); k <= std::min(kStartViewWidth - 1, c + radius); ++k) {
      sum += view.at(k, r);
      ++n;
    }
  }
  return static_cast<float>(sum) / static_cast<float>(n);
}
void detailOf(const StartView& view, Detail& out) {
  for (int row = 0; row < kStartViewHeight; ++row) {
    for (int c = 0; c < kStartViewWidth; ++c) {
      out[static_cast<std::size_t>(row) * kStartViewWidth + static_cast<std::size_t>(c)] =
          boxMean(view, c, row, kDetailInnerRadius) - boxMean(view, c, row, kDetailOuterRadius);
    }
  }
}

/// Pearson correlation of start column c and current column c + shift over the overlap.
double correlationAt(const Detail& start, const Detail& current, int shift) {
  const int first = std::max(0, -shift);
  const int last = std::min(kStartViewWidth, kStartViewWidth - shift);
  if (last - first < 2) {
    return 0.0;
  }
  double sa = 0.0;
  double sb = 0.0;
  double saa = 0.0;
  double sbb = 0.0;
  double sab = 0.0;
  for (int row = 0; row < kCompareRows; ++row) {
    const float* a = start.data() + static_cast<std::size_t>(row) * kStartViewWidth;
    const float* b = current.data() + static_cast<std::size_t>(row) * kStartViewWidth;
    for (int c = first; c < last; ++c) {
      const auto x = static_cast<double>(a[c]);
      const auto y = static_cast<double>(b[c + shift]);
      sa += x;
      sb += y;
      saa += x * x;
      sbb += y * y;
      sab += x * y;
    }
  }
  const double n = static_cast<double>(last - first) * kCompareRows;
  const double cov = sab - sa * sb / n;
  const double va = saa - sa * sa / n;
  const double vb = sbb - sb * sb / n;
  if (va <= 0.0 || vb <= 0.0) {
    return 0.0;
  }
  return cov / std::sqrt(va * vb);
}

std::string fixed(double v, int decimals) {
  std::array<char, 64> buffer{};
  const std::to_chars_result r = std::to_chars(buffer.data(), buffer.data() + buffer.size(), v,
                                               std::chars_format::fixed, decimals);
  return r.ec == std::errc{} ? std::string(buffer.data(), r.ptr) : std::string("?");
}

}  // namespace

bool makeStartView(const core::ImageView& image, double hfov_deg, std::int64_t timestamp_ns,
                   StartView& out) {
  if (!image.valid() || image.width < kStartViewWidth || image.height < kStartViewHeight ||
      !(hfov_deg > 0.0 && hfov_deg < 180.0)) {
    return false;
  }
  // Column x's centre sits at azimuth atan((x + 0.5 − cx) / f); view column j covers the
  // azimuths [−hfov/2 + j·step, −hfov/2 + (j+1)·step). The bounds, in image x:
  const double cx = 0.5 * image.width;
  const double half_rad = 0.5 * hfov_deg * kRadPerDeg;
  const double focal_px = cx / std::tan(half_rad);
  const double step_rad = 2.0 * half_rad / kStartViewWidth;
  std::array<double, kStartViewWidth + 1> bound{};
  for (int j = 0; j <= kStartViewWidth; ++j) {
    bound[static_cast<std::size_t>(j)] = cx + focal_px * std::tan(-half_rad + j * step_rad);
  }
  std::array<std::uint32_t, kStartViewPixels> sum{};
  std::array<std::uint32_t, kStartViewPixels> count{};
  std::array<std::uint8_t, 4096> column_of{};  // image width ≤ 4096 (the config's range)
  const int width = std::min(image.width, 4096);
  for (int x = 0, j = 0; x < width; ++x) {
    const double centre = x + 0.5;
    while (j < kStartViewWidth - 1 && centre >= bound[static_cast<std::size_t>(j) + 1]) {
      ++j;
    }
    column_of[static_cast<std::size_t>(x)] = static_cast<std::uint8_t>(j);
  }
  for (int y = 0; y < image.height; ++y) {
    const int row = static_cast<int>(static_cast<long long>(y) * kStartViewHeight / image.height);
    const std::uint8_t* p = image.row(y);
    const std::size_t base = static_cast<std::size_t>(row) * kStartViewWidth;
    for (int x = 0; x < width; ++x) {
      const std::size_t i = base + column_of[static_cast<std::size_t>(x)];
      sum[i] += p[x];
      ++count[i];
    }
  }
  for (std::size_t i = 0; i < kStartViewPixels; ++i) {
    out.pixels[i] =
        count[i] == 0 ? 0 : static_cast<std::uint8_t>((sum[i] + count[i] / 2) / count[i]);
  }
  out.timestamp_ns = timestamp_ns;
  out.hfov_deg = hfov_deg;
  out.width = kStartViewWidth;
  out.height = kStartViewHeight;
  return true;
}

std::optional<std::string> validate(const StartCheckParams& params, double hfov_deg) {
  std::optional<std::string> error;
  forEachStartCheckParam(params, [&](const core::ParamInfo& info, const auto& value) {
    using Value = std::decay_t<decltype(value)>;
    if (error || std::is_same_v<Value, bool>) {
      return;
    }
    const auto v = static_cast<double>(value);
    if (!(v >= info.min && v <= info.max)) {
      std::ostringstream out;
      out << "start_check." << info.name << " = " << v << " is outside [" << info.min << ", "
          << info.max << "] " << info.unit;
      error = out.str();
    }
  });
  if (error) {
    return error;
  }
  if (params.search_deg < params.max_heading_deg) {
    return "start_check.search must be at least start_check.max_heading";
  }
  if (params.views % 2 == 0) {
    return "start_check.views = " + std::to_string(params.views) +
           " must be odd (the median of an odd number of views)";
  }
  // The control thread answers nothing else while it waits for the views.
  if ((params.views - 1) * params.view_interval_s > kMaxExtraViewsWait_s) {
    return "start_check.views = " + std::to_string(params.views) + " at view_interval " +
           fixed(params.view_interval_s, 2) + " s would take more than " +
           fixed(kMaxExtraViewsWait_s, 0) + " s (divsd answers no other request meanwhile)";
  }
  if (params.search_deg > 0.5 * hfov_deg) {
    return "start_check.search = " + fixed(params.search_deg, 1) +
           " deg exceeds half the camera's field of view (" + fixed(0.5 * hfov_deg, 1) + " deg)";
  }
  return std::nullopt;
}

bool medianStartView(std::span<const StartView> views, StartView& out) {
  if (views.empty() || views.size() > kMaxMedianViews || views.size() % 2 == 0) {
    return false;
  }
  for (const StartView& view : views) {
    if (!view.valid() || view.hfov_deg != views.front().hfov_deg) {
      return false;
    }
  }
  const std::size_t middle = views.size() / 2;
  std::array<std::uint8_t, kMaxMedianViews> values{};
  for (std::size_t i = 0; i < kStartViewPixels; ++i) {
    for (std::size_t k = 0; k < views.size(); ++k) {
      values[k] = views[k].pixels[i];
    }
    std::uint8_t* const first = values.data();
    std::nth_element(first, first + middle, first + views.size());
    out.pixels[i] = values[middle];
  }
  out.timestamp_ns = views.back().timestamp_ns;
  out.hfov_deg = views.front().hfov_deg;
  out.width = views.front().width;
  out.height = views.front().height;
  return true;
}

StartMatch matchStartView(const StartView& start, const StartView& current, double search_deg) {
  StartMatch m;
  if (!start.valid()) {
    m.problem = "the route has no start view";
    return m;
  }
  if (!current.valid()) {
    m.problem = "no camera frame to compare with the route's start";
    return m;
  }
  if (std::abs(start.hfov_deg - current.hfov_deg) > kMaxHfovMismatch_deg) {
    m.problem = "the camera's field of view is not the one the route was taught with";
    return m;
  }
  if (viewStd(current) < kMinStd_grey) {
    m.problem = "the camera's view is blank (covered, dark or stalled)";
    return m;
  }
  if (viewStd(start) < kMinStd_grey) {
    m.problem = "the route's start view is blank";
    return m;
  }
  const double step_deg = start.hfov_deg / kStartViewWidth;
  const int max_shift =
      std::clamp(static_cast<int>(std::floor(search_deg / step_deg)), 0, kStartViewWidth / 2);
  Detail a;
  Detail b;
  detailOf(start, a);
  detailOf(current, b);
  std::array<double, kStartViewWidth + 1> score{};
  int best = 0;
  for (int s = -max_shift; s <= max_shift; ++s) {
    const double c = correlationAt(a, b, s);
    const int slot = s + max_shift;
    const int best_slot = best + max_shift;
    score[static_cast<std::size_t>(slot)] = c;
    if (s == -max_shift || c > score[static_cast<std::size_t>(best_slot)]) {
      best = s;
    }
  }
  const auto at = [&](int s) {
    const int slot = s + max_shift;
    return score[static_cast<std::size_t>(slot)];
  };
  double runner_up = -1.0;
  for (int s = -max_shift; s <= max_shift; ++s) {
    if (std::abs(s - best) >= kRunnerUpDistance_columns) {
      runner_up = std::max(runner_up, at(s));
    }
  }
  double refined = best;
  if (best > -max_shift && best < max_shift) {
    const double l = at(best - 1);
    const double c = at(best);
    const double r = at(best + 1);
    const double curvature = l - 2.0 * c + r;
    if (curvature < 0.0) {
      refined = best + std::clamp(0.5 * (l - r) / curvature, -0.5, 0.5);
    }
  }
  m.valid = true;
  m.score = at(best);
  m.runner_up_score = runner_up;
  m.shift_columns = refined;
  m.heading_offset_deg = refined * step_deg;
  return m;
}

std::optional<double> startHeading_rad(const StartMatch& match, const StartCheckParams& params) {
  if (!match.valid || !(match.score >= params.heading_min_score) ||
      !(std::abs(match.heading_offset_deg) <= params.max_heading_deg)) {
    return std::nullopt;
  }
  return match.heading_offset_deg * kRadPerDeg;
}

bool startCheckWantsMoreViews(const StartMatch& first, const StartCheckParams& params) {
  return params.views > 1 && !(first.valid && first.score >= params.min_score);
}

std::optional<std::string> startRefusal(const StartMatch& match, const StartCheckParams& params) {
  if (!match.valid) {
    return std::string("cannot check the start: ") +
           (match.problem != nullptr ? match.problem : "no comparison");
  }
  if (match.score < params.min_score) {
    return "not at the route's start: the view matches at best " + fixed(match.score, 2) +
           " (needs " + fixed(params.min_score, 2) + ")";
  }
  if (std::abs(match.heading_offset_deg) > params.max_heading_deg) {
    return "heading " + fixed(std::abs(match.heading_offset_deg), 0) + "\u00b0 " +
           (match.heading_offset_deg > 0.0 ? "left" : "right") + " of the route's start (at most " +
           fixed(params.max_heading_deg, 0) + "\u00b0)";
  }
  return std::nullopt;
}

}  // namespace divsnav::nav
