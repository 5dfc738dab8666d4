#include "divsnav/review/sim_outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string_view>
#include <utility>

#include "divsnav/common/atomic_file.h"
#include "divsnav/review/figures.h"
#include "divsnav/review/svg_plot.h"

namespace divsnav::review {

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
  for (const sim::PathRow& r : replay.rows) {
    // A CSV row in printf formats (GCC 12 has no std::format); a row fits the buffer.
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): snprintf is the formatter here.
    (void)std::snprintf(
        line, sizeof line,
        "%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%.3f,%.4f,%.4f,%.4f,"
        "%.4f,%s,%.5f,%.4f\n",
        r.t_s, r.teach.x_m, r.teach.y_m, r.teach.theta_rad, r.truth.x_m, r.truth.y_m,
        r.truth.theta_rad, r.odometry.x_m, r.odometry.y_m, r.odometry.theta_rad, r.distance_m,
        r.shift_columns, r.delta_theta_deg, r.delta_y_m, r.confidence, r.command.linear_mps,
        r.command.angular_radps, nav::toString(r.state), r.lateral_error_m, r.heading_error_deg);
    out += line;
  }
  return writeAtomically(path, out, error);
}

bool writeEstimatesCsv(const std::string& path, const std::vector<EstimateRow>& estimates,
                       std::string* error) {
  std::string out =
      "pairing,t,distance,teach_index,shift,confidence,delta_theta_deg,delta_y_m,maneuver,"
      "ground_lateral_m,ground_confidence,heading_target_deg,filter_heading_deg,filter_lateral_m,"
      "filter_heading_std_deg,filter_lateral_std_m,filter_shift,filter_ground,true_heading_deg,"
      "true_lateral_m,filter_bias_deg_per_m,filter_bias_std_deg_per_m\n";
  const auto verdict = [](msg::FilterVerdict v) {
    return v == msg::FilterVerdict::kAccepted   ? "accepted"
           : v == msg::FilterVerdict::kRejected ? "rejected"
                                                : "";
  };
  constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
  char line[512];
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const EstimateRow& e = estimates[i];
    // A CSV row in printf formats (GCC 12 has no std::format); a row fits the buffer.
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): snprintf is the formatter here.
    (void)std::snprintf(
        line, sizeof line,
        "%zu,%.3f,%.4f,%zu,%d,%.4f,%.3f,%.4f,%d,%s,%.4f,%.3f,%.3f,%.4f,%.3f,%.4f,%s,%s,%.3f,%.4f,"
        "%.4f,%.4f\n",
        i, e.t_s, e.estimate.distance_m, e.estimate.teach_index, e.estimate.shift_columns,
        e.estimate.confidence, e.estimate.delta_theta_deg, e.estimate.delta_y_m, e.maneuver ? 1 : 0,
        e.estimate.ground_valid ? std::to_string(e.estimate.ground_lateral_m).c_str() : "",
        e.estimate.ground_confidence, e.heading_target_deg, e.filter.heading_rad * kDegPerRad,
        e.filter.lateral_m, e.filter.heading_std_rad * kDegPerRad, e.filter.lateral_std_m,
        verdict(e.filter.shift), verdict(e.filter.ground), e.true_heading_deg, e.true_lateral_m,
        e.filter.bias_rad_per_m * kDegPerRad, e.filter.bias_std_rad_per_m * kDegPerRad);
    out += line;
  }
  return writeAtomically(path, out, error);
}

bool plotPaths(const std::string& path, const TeachResult& teach,
               const std::vector<PathSeries>& replays, std::string* error) {
  SvgPlot plot(PlotFrame{1100, 600, 72, 24, 32, 48,
                         "Paths from above (Fig. 12): teach dashed, replays solid, odometry thin",
                         "x (m)", "y (m, exaggerated)"});
  std::vector<double> x;
  std::vector<double> y;
  for (const msg::Pose2& p : teach.true_path) {
    x.push_back(p.x_m);
    y.push_back(p.y_m);
  }
  plot.addLine("teach (true)", std::move(x), std::move(y), "#000", 2.0, true);
  for (std::size_t i = 0; i < replays.size(); ++i) {
    std::vector<double> tx;
    std::vector<double> ty;
    std::vector<double> ox;
    std::vector<double> oy;
    for (const sim::PathRow& r : replays[i].replay->rows) {
      tx.push_back(r.truth.x_m);
      ty.push_back(r.truth.y_m);
      ox.push_back(r.odometry.x_m);
      oy.push_back(r.odometry.y_m);
    }
    plot.addLine(replays[i].label, std::move(tx), std::move(ty), seriesColor(i), 2.0);
    if (i == 0) {
      plot.addLine(replays[i].label + " (odometry)", std::move(ox), std::move(oy), "#999", 1.0);
    }
  }
  return writeAtomically(path, plot.render("paths") + "\n", error);
}

bool plotShifts(const std::string& path, const std::vector<EstimateSeries>& series,
                std::string* error) {
  SvgPlot plot(PlotFrame{1100, 600, 72, 24, 32, 48,
                         "Shift estimate per pairing (Fig. 8); s > 0: replay content to the right",
                         "change image pairing", "shift s (columns)"});
  for (std::size_t i = 0; i < series.size(); ++i) {
    std::vector<double> k;
    std::vector<double> s;
    std::vector<double> mk;
    std::vector<double> ms;
    for (std::size_t j = 0; j < series[i].rows->size(); ++j) {
      const EstimateRow& r = (*series[i].rows)[j];
      k.push_back(static_cast<double>(j));
      s.push_back(r.estimate.shift_columns);
      if (r.maneuver) {
        mk.push_back(static_cast<double>(j));
        ms.push_back(r.estimate.shift_columns);
      }
    }
    plot.addLine(series[i].label, std::move(k), std::move(s), seriesColor(i), 2.0);
    if (!mk.empty()) {
      plot.addPoints(series[i].label + ": manoeuvre", std::move(mk), std::move(ms), seriesColor(i),
                     4.0);
    }
  }
  return writeAtomically(path, plot.render("shift") + "\n", error);
}

bool plotLikelihood(const std::string& path, const std::vector<EstimateRow>& rows,
                    std::string* error) {
  std::vector<ShiftSample> vectors;
  std::vector<double> sx;
  std::vector<double> sy;
  for (const EstimateRow& r : rows) {
    ShiftSample v;
    v.distance_m = r.estimate.distance_m;
    v.first_index = -static_cast<int>(r.shift_vector.size() / 2);
    v.values.assign(r.shift_vector.begin(), r.shift_vector.end());
    vectors.push_back(std::move(v));
    sx.push_back(r.estimate.distance_m);
    sy.push_back(r.estimate.shift_columns);
  }
  const auto plot =
      likelihoodPlot("Shift likelihood (Fig. 5): S normalised per pairing, red = selected", vectors,
                     std::move(sx), std::move(sy));
  const std::string svg =
      plot ? plot->render("likelihood")
           : SvgPlot(PlotFrame{720, 360, 64, 16, 28, 44, "Shift likelihood (Fig. 5): no estimate",
                               "replay distance (m)", "shift s (columns, + = left)"})
                 .render("likelihood");
  return writeAtomically(path, svg + "\n", error);
}

}  // namespace divsnav::review
