#include "divsnav/sim/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <span>
#include <string_view>
#include <utility>

#include "divsnav/common/atomic_file.h"

namespace divsnav::sim {

namespace {

/// Replaces \a path with \a text, wholly or not at all (DESIGN.md §6).
/// \param[out] error the helper's line (path and reason) on failure.
bool writeAtomically(const std::string& path, std::string_view text, std::string* error) {
  if (auto e = common::writeFileAtomically(path, text)) {
    *error = std::move(*e);
    return false;
  }
  return true;
}

/// A plot area with linear axes, ticks and labels, drawn with OpenCV.
class Axes {
 public:
  Axes(int width, int height, double x0, double x1, double y0, double y1, const std::string& title,
       const std::string& xlabel, const std::string& ylabel)
      : image_(height, width, CV_8UC3, cv::Scalar(255, 255, 255)),
        x0_(x0),
        x1_(x1 > x0 ? x1 : x0 + 1.0),
        y0_(y0),
        y1_(y1 > y0 ? y1 : y0 + 1.0) {
    left_ = 80;
    right_ = width - 30;
    top_ = 50;
    bottom_ = height - 60;
    cv::rectangle(image_, {left_, top_}, {right_, bottom_}, cv::Scalar(0, 0, 0), 1);
    text(title, {left_, 22}, 0.6);
    text(xlabel, {(left_ + right_) / 2 - 40, height - 15}, 0.5);
    text(ylabel, {5, top_ - 10}, 0.45);  // above the axes: never on a tick label
    ticks();
  }
  cv::Point map(double x, double y) const {
    const double px = left_ + (x - x0_) / (x1_ - x0_) * (right_ - left_);
    const double py = bottom_ - (y - y0_) / (y1_ - y0_) * (bottom_ - top_);
    return {static_cast<int>(std::lround(px)), static_cast<int>(std::lround(py))};
  }
  void line(const std::vector<cv::Point2d>& points, const cv::Scalar& color, int thickness,
            bool dashed = false) {
    for (std::size_t i = 1; i < points.size(); ++i) {
      if (dashed && (i / 6) % 2 == 1) {
        continue;
      }
      cv::Point a = map(points[i - 1].x, points[i - 1].y);
      cv::Point b = map(points[i].x, points[i].y);
      if (cv::clipLine(area(), a, b)) {  // nothing is drawn outside the plot area
        cv::line(image_, a, b, color, thickness, cv::LINE_AA);
      }
    }
  }
  void dot(double x, double y, const cv::Scalar& color, int radius = 2) {
    cv::circle(image_, map(x, y), radius, color, cv::FILLED, cv::LINE_AA);
  }
  void legend(int row, const std::string& label, const cv::Scalar& color) {
    const cv::Point at(right_ - 230, top_ + 18 + 18 * row);
    cv::line(image_, at, at + cv::Point(25, 0), color, 2, cv::LINE_AA);
    text(label, at + cv::Point(32, 5), 0.45);
  }
  void text(const std::string& s, cv::Point at, double scale) {
    cv::putText(image_, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  cv::Mat& image() { return image_; }
  cv::Rect area() const {
    return cv::Rect(left_ + 1, top_ + 1, right_ - left_ - 1, bottom_ - top_ - 1);
  }
  /// Encodes the image in memory (the format from the extension, as cv::imwrite() would) and
  /// replaces \a path with it atomically: a crash never leaves a truncated PNG.
  bool save(const std::string& path, std::string* error) {
    std::vector<std::uint8_t> encoded;
    if (!cv::imencode(std::filesystem::path(path).extension().string(), image_, encoded)) {
      *error = path + ": cannot encode the plot";
      return false;
    }
    if (auto e = common::writeFileAtomically(path, std::as_bytes(std::span(encoded)))) {
      *error = std::move(*e);
      return false;
    }
    return true;
  }

 private:
  static double niceStep(double span) {
    const double raw = span / 8.0;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0, 10.0}) {
      if (m * p >= raw) {
        return m * p;
      }
    }
    return 10.0 * p;
  }
  void ticks() {
    char label[32];
    const double sx = niceStep(x1_ - x0_);
    for (double x = std::ceil(x0_ / sx) * sx; x <= x1_ + 1e-9; x += sx) {
      const cv::Point p = map(x, y0_);
      cv::line(image_, p, p + cv::Point(0, 5), cv::Scalar(0, 0, 0));
      cv::line(image_, map(x, y0_), map(x, y1_), cv::Scalar(235, 235, 235));
      std::snprintf(label, sizeof label, "%g", std::abs(x) < 1e-12 ? 0.0 : x);
      text(label, p + cv::Point(-10, 20), 0.4);
    }
    const double sy = niceStep(y1_ - y0_);
    for (double y = std::ceil(y0_ / sy) * sy; y <= y1_ + 1e-9; y += sy) {
      const cv::Point p = map(x0_, y);
      cv::line(image_, p, p - cv::Point(5, 0), cv::Scalar(0, 0, 0));
      cv::line(image_, map(x0_, y), map(x1_, y), cv::Scalar(235, 235, 235));
      std::snprintf(label, sizeof label, "%g", std::abs(y) < 1e-12 ? 0.0 : y);
      text(label, p + cv::Point(-60, 5), 0.4);
    }
  }

  cv::Mat image_;
  double x0_, x1_, y0_, y1_;
  int left_, right_, top_, bottom_;
};

const cv::Scalar kPalette[] = {{200, 60, 30},  {30, 30, 200}, {40, 150, 40}, {0, 140, 230},
                               {150, 40, 150}, {120, 120, 0}, {60, 60, 60},  {0, 200, 200}};

cv::Scalar color(std::size_t i) {
  return kPalette[i % (sizeof kPalette / sizeof kPalette[0])];
}

}  // namespace

bool writeMetricsJson(const std::string& path, const RunMetrics& m, const std::string& scenario,
                      const std::string& mode, std::string* error) {
  nlohmann::ordered_json j;
  j["scenario"] = scenario;
  j["control_mode"] = mode;
  j["completed"] = m.completed;
  j["route_length_m"] = m.route_length_m;
  j["final_lateral_error_m"] = m.final_lateral_error_m;
  j["final_heading_error_deg"] = m.final_heading_error_deg;
  j["max_lateral_error_m"] = m.max_lateral_error_m;
  j["mean_abs_lateral_error_m"] = m.mean_abs_lateral_error_m;
  j["final_along_track_error_m"] = m.final_along_track_error_m;
  j["final_position_error_m"] = m.final_position_error_m;
  j["initial_lateral_error_m"] = m.initial_lateral_error_m;
  j["maneuvers"] = m.maneuvers;
  j["estimates"] = m.estimates;
  return writeAtomically(path, j.dump(2) + "\n", error);
}

bool writePathCsv(const std::string& path, const ReplayResult& replay, std::string* error) {
  std::string out =
      "t,teach_x,teach_y,teach_theta,true_x,true_y,true_theta,odom_x,odom_y,odom_theta,"
      "distance,shift,delta_theta_deg,delta_y_m,confidence,cmd_v,cmd_w,state,"
      "lateral_error_m,heading_error_deg\n";
  char line[512];
  for (const PathRow& r : replay.rows) {
    std::snprintf(line, sizeof line,
                  "%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%.3f,%.4f,%.4f,%.4f,"
                  "%.4f,%s,%.5f,%.4f\n",
                  r.t_s, r.teach.x_m, r.teach.y_m, r.teach.theta_rad, r.truth.x_m, r.truth.y_m,
                  r.truth.theta_rad, r.odometry.x_m, r.odometry.y_m, r.odometry.theta_rad,
                  r.distance_m, r.shift_columns, r.delta_theta_deg, r.delta_y_m, r.confidence,
                  r.command.linear_mps, r.command.angular_radps, nav::toString(r.state),
                  r.lateral_error_m, r.heading_error_deg);
    out += line;
  }
  return writeAtomically(path, out, error);
}

bool writeEstimatesCsv(const std::string& path, const std::vector<EstimateRow>& estimates,
                       std::string* error) {
  std::string out =
      "pairing,t,distance,teach_index,shift,confidence,delta_theta_deg,delta_y_m,maneuver,"
      "ground_lateral_m,ground_confidence,heading_target_deg\n";
  char line[256];
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const EstimateRow& e = estimates[i];
    std::snprintf(
        line, sizeof line, "%zu,%.3f,%.4f,%zu,%d,%.4f,%.3f,%.4f,%d,%s,%.4f,%.3f\n", i, e.t_s,
        e.estimate.distance_m, e.estimate.teach_index, e.estimate.shift_columns,
        e.estimate.confidence, e.estimate.delta_theta_deg, e.estimate.delta_y_m, e.maneuver ? 1 : 0,
        e.estimate.ground_valid ? std::to_string(e.estimate.ground_lateral_m).c_str() : "",
        e.estimate.ground_confidence, e.heading_target_deg);
    out += line;
  }
  return writeAtomically(path, out, error);
}

bool plotPaths(const std::string& path, const TeachResult& teach,
               const std::vector<PathSeries>& replays, std::string* error) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto extend = [&](const msg::Pose2& p) {
    x0 = std::min(x0, p.x_m);
    x1 = std::max(x1, p.x_m);
    y0 = std::min(y0, p.y_m);
    y1 = std::max(y1, p.y_m);
  };
  for (const msg::Pose2& p : teach.true_path) {
    extend(p);
  }
  for (const PathSeries& s : replays) {
    for (const PathRow& r : s.replay->rows) {
      extend(r.truth);
    }
  }
  const double ypad = std::max(0.1, 0.1 * (y1 - y0));
  Axes axes(1100, 600, x0 - 0.2, x1 + 0.2, y0 - ypad, y1 + ypad,
            "Paths from above (Fig. 12): teach dashed, replays solid, odometry thin", "x [m]",
            "y [m]");
  std::vector<cv::Point2d> points;
  for (const msg::Pose2& p : teach.true_path) {
    points.emplace_back(p.x_m, p.y_m);
  }
  axes.line(points, cv::Scalar(0, 0, 0), 2, true);
  axes.legend(0, "teach (true)", cv::Scalar(0, 0, 0));
  for (std::size_t i = 0; i < replays.size(); ++i) {
    std::vector<cv::Point2d> truth, odometry;
    for (const PathRow& r : replays[i].replay->rows) {
      truth.emplace_back(r.truth.x_m, r.truth.y_m);
      odometry.emplace_back(r.odometry.x_m, r.odometry.y_m);
    }
    axes.line(truth, color(i), 2);
    if (i == 0) {
      axes.line(odometry, color(i) * 0.5 + cv::Scalar(128, 128, 128), 1);
    }
    axes.legend(static_cast<int>(i) + 1, replays[i].label, color(i));
  }
  return axes.save(path, error);
}

bool plotShifts(const std::string& path, const std::vector<EstimateSeries>& series,
                std::string* error) {
  std::size_t n = 1;
  int smin = -1, smax = 1;
  for (const EstimateSeries& s : series) {
    n = std::max(n, s.rows->size());
    for (const EstimateRow& r : *s.rows) {
      smin = std::min(smin, r.estimate.shift_columns);
      smax = std::max(smax, r.estimate.shift_columns);
    }
  }
  Axes axes(1100, 600, 0.0, static_cast<double>(n), smin - 1.0, smax + 1.0,
            "Shift estimate per pairing (Fig. 8); s > 0: replay content to the right",
            "change image pairing", "shift [columns]");
  for (std::size_t i = 0; i < series.size(); ++i) {
    std::vector<cv::Point2d> points;
    for (std::size_t k = 0; k < series[i].rows->size(); ++k) {
      points.emplace_back(static_cast<double>(k), (*series[i].rows)[k].estimate.shift_columns);
    }
    axes.line(points, color(i), 2);
    for (std::size_t k = 0; k < series[i].rows->size(); ++k) {
      if ((*series[i].rows)[k].maneuver) {
        axes.dot(static_cast<double>(k), (*series[i].rows)[k].estimate.shift_columns, color(i), 4);
      }
    }
    axes.legend(static_cast<int>(i), series[i].label, color(i));
  }
  return axes.save(path, error);
}

bool plotLikelihood(const std::string& path, const std::vector<EstimateRow>& rows,
                    std::string* error) {
  std::size_t length = 0;
  for (const EstimateRow& r : rows) {
    length = std::max(length, r.shift_vector.size());
  }
  const int half = static_cast<int>(length / 2);
  Axes axes(1100, 600, 0.0, static_cast<double>(std::max<std::size_t>(rows.size(), 1)), -half - 0.5,
            half + 0.5,
            "Shift likelihood over time (Fig. 5): S normalised per pairing, red = selected",
            "change image pairing", "shift s [columns]");
  if (length > 0 && !rows.empty()) {
    cv::Mat map(static_cast<int>(length), static_cast<int>(rows.size()), CV_8UC1, cv::Scalar(0));
    for (std::size_t c = 0; c < rows.size(); ++c) {
      const auto& s = rows[c].shift_vector;
      if (s.empty()) {
        continue;
      }
      const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
      const double span = *hi - *lo;
      for (std::size_t k = 0; k < s.size(); ++k) {
        const double v = span > 0.0 ? (s[k] - *lo) / span : 0.0;
        // Row 0 of the map is the largest shift (top of the plot).
        map.at<std::uint8_t>(static_cast<int>(length - 1 - k), static_cast<int>(c)) =
            static_cast<std::uint8_t>(std::lround(255.0 * v));
      }
    }
    cv::Mat scaled, coloured;
    const cv::Rect area = axes.area();
    cv::resize(map, scaled, area.size(), 0, 0, cv::INTER_NEAREST);
    cv::cvtColor(scaled, coloured, cv::COLOR_GRAY2BGR);
    coloured.copyTo(axes.image()(area));
    for (std::size_t c = 0; c < rows.size(); ++c) {
      axes.dot(static_cast<double>(c) + 0.5, rows[c].estimate.shift_columns, cv::Scalar(0, 0, 255),
               2);
    }
  }
  return axes.save(path, error);
}

}  // namespace divsnav::sim
