#include "divsnav/review/report_html.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <system_error>
#include <vector>

#include "divsnav/review/svg_plot.h"

namespace divsnav::review {
namespace {

constexpr double kNsPerS = 1e9;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::string_view kTeachColor = "#1f77b4";
constexpr std::array<std::string_view, 4> kReplayColors{"#d62728", "#ff7f0e", "#2ca02c", "#9467bd"};

std::string replayColor(int number) {
  return std::string(kReplayColors[static_cast<std::size_t>(number - 1) % kReplayColors.size()]);
}

std::string num(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string segmentName(const Segment& s) {
  return (s.kind == Segment::Kind::kTeach ? "teach " : "replay ") + std::to_string(s.number);
}

std::vector<const Segment*> replays(const FlightLogData& d) {
  std::vector<const Segment*> out;
  for (const Segment& s : d.segments) {
    if (s.kind == Segment::Kind::kReplay) {
      out.push_back(&s);
    }
  }
  return out;
}

std::string figure(const std::string& id, const std::string& title, const std::string& body) {
  return "<section class=\"figure\" id=\"" + id + "\">\n<h2>" + escapeXml(title) + "</h2>\n" +
         (body.empty() ? "<p class=\"empty\">No data for this figure in the log.</p>\n" : body) +
         "</section>\n";
}

// 1. Paths seen from above.
std::string pathsFigure(const FlightLogData& d) {
  std::string body;
  SvgPlot odo(PlotFrame{560, 420, 64, 16, 28, 48, "Odometry (each phase from its own start)",
                        "x (m)", "y (m)"});
  odo.setEqualAspect(true);
  bool any = false;
  for (const Segment& s : d.segments) {
    if (s.odometry.empty()) {
      continue;
    }
    std::vector<double> x, y;
    for (const OdometrySample& o : s.odometry) {
      x.push_back(o.pose.x_m);
      y.push_back(o.pose.y_m);
    }
    const bool teach = s.kind == Segment::Kind::kTeach;
    odo.addLine(segmentName(s), std::move(x), std::move(y),
                teach ? std::string(kTeachColor) : replayColor(s.number), teach ? 2.0 : 1.5,
                !teach);
    any = true;
  }
  if (any) {
    body += odo.render("fig-paths-odometry");
  }
  SvgPlot truth(
      PlotFrame{560, 420, 64, 16, 28, 48, "Ground truth (world frame)", "x (m)", "y (m)"});
  truth.setEqualAspect(true);
  bool any_truth = false;
  for (const Segment& s : d.segments) {
    if (s.ground_truth.empty()) {
      continue;
    }
    std::vector<double> x, y;
    for (const GroundTruthSample& g : s.ground_truth) {
      x.push_back(g.pose.x_m);
      y.push_back(g.pose.y_m);
    }
    const bool teach = s.kind == Segment::Kind::kTeach;
    truth.addLine("true " + segmentName(s), std::move(x), std::move(y),
                  teach ? std::string(kTeachColor) : replayColor(s.number), teach ? 2.0 : 1.5,
                  !teach);
    any_truth = true;
  }
  if (any_truth) {
    body += truth.render("fig-paths-truth");
  }
  return figure("fig-paths", "1. Paths seen from above", body);
}

// 2. Shift and confidence against replay distance.
std::string shiftFigure(const FlightLogData& d) {
  std::string body;
  for (const Segment* s : replays(d)) {
    std::vector<double> x, shift, conf;
    for (const EstimateSample& e : s->estimates) {
      if (e.is_estimate) {
        x.push_back(e.distance_m);
        shift.push_back(e.shift_columns);
        conf.push_back(e.confidence);
      }
    }
    if (x.empty()) {
      continue;
    }
    const std::string n = std::to_string(s->number);
    SvgPlot ps(PlotFrame{720, 260, 64, 16, 28, 44, "Replay " + n + ": selected shift",
                         "replay distance (m)", "shift (columns)"});
    ps.addLine("", x, shift, replayColor(s->number), 1.0);
    ps.addPoints("shift s", x, shift, replayColor(s->number), 1.8);
    body += ps.render("fig-shift-" + n + "-columns");
    SvgPlot pc(PlotFrame{720, 220, 64, 16, 28, 44, "Replay " + n + ": confidence",
                         "replay distance (m)", "confidence (0..1)"});
    pc.setYRange({0.0, 1.0});
    pc.addLine("confidence", x, conf, "#555", 1.2);
    body += pc.render("fig-shift-" + n + "-confidence");
  }
  return figure("fig-shift", "2. Shift and confidence against replay distance", body);
}

// 3. The shift-likelihood map.
std::string likelihoodFigure(const FlightLogData& d) {
  std::string body;
  for (const Segment* s : replays(d)) {
    if (s->shifts.empty()) {
      continue;
    }
    int lo = std::numeric_limits<int>::max();
    int hi = std::numeric_limits<int>::min();
    for (const ShiftSample& v : s->shifts) {
      if (!v.values.empty()) {
        lo = std::min(lo, v.first_index);
        hi = std::max(hi, v.first_index + static_cast<int>(v.values.size()) - 1);
      }
    }
    if (lo > hi) {
      continue;
    }
    const int rows = hi - lo + 1;
    const int columns = static_cast<int>(s->shifts.size());
    HeatMap map;
    map.rows = rows;
    map.columns = columns;
    map.x = {0.0, static_cast<double>(columns)};
    map.y = {lo - 0.5, hi + 0.5};
    map.values.assign(static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns), 0.0F);
    std::map<std::int64_t, int> selected;
    for (const EstimateSample& e : s->estimates) {
      if (e.is_estimate) {
        selected[e.timestamp_ns] = e.shift_columns;
      }
    }
    std::vector<double> sx, sy;
    for (int c = 0; c < columns; ++c) {
      const ShiftSample& v = s->shifts[static_cast<std::size_t>(c)];
      float vmin = std::numeric_limits<float>::infinity();
      float vmax = -vmin;
      for (float f : v.values) {
        if (std::isfinite(f)) {
          vmin = std::min(vmin, f);
          vmax = std::max(vmax, f);
        }
      }
      const float span = vmax > vmin ? vmax - vmin : 1.0F;
      for (std::size_t i = 0; i < v.values.size(); ++i) {
        const int shift = v.first_index + static_cast<int>(i);
        const int row = hi - shift;  // row 0 at the top: the largest shift
        const float f = v.values[i];
        map.values[static_cast<std::size_t>(row) * static_cast<std::size_t>(columns) +
                   static_cast<std::size_t>(c)] = std::isfinite(f) ? (f - vmin) / span : 0.0F;
      }
      if (const auto it = selected.find(v.timestamp_ns); it != selected.end()) {
        sx.push_back(c + 0.5);
        sy.push_back(it->second);
      }
    }
    // A long replay's columns are averaged in bins: the image stays a few hundred kB.
    constexpr int kMaxColumns = 1200;
    if (columns > kMaxColumns) {
      const int bins = kMaxColumns;
      std::vector<float> binned(static_cast<std::size_t>(rows) * bins, 0.0F);
      for (int b = 0; b < bins; ++b) {
        const int c0 = static_cast<int>(static_cast<long long>(b) * columns / bins);
        const int c1 = static_cast<int>(static_cast<long long>(b + 1) * columns / bins);
        for (int r = 0; r < rows; ++r) {
          float sum = 0.0F;
          for (int c = c0; c < c1; ++c) {
            sum += map.values[static_cast<std::size_t>(r) * static_cast<std::size_t>(columns) +
                              static_cast<std::size_t>(c)];
          }
          binned[static_cast<std::size_t>(r) * bins + static_cast<std::size_t>(b)] =
              sum / static_cast<float>(std::max(1, c1 - c0));
        }
      }
      map.values = std::move(binned);
      map.columns = bins;
    }
    const std::string n = std::to_string(s->number);
    SvgPlot p(PlotFrame{720, 360, 64, 16, 28, 44,
                        "Replay " + n + ": shift vectors, normalised per column",
                        "estimate number (in order)", "shift s (columns)"});
    p.setXRange(map.x);
    p.setYRange(map.y);
    p.setHeatMap(std::move(map));
    p.addPoints("selected shift", std::move(sx), std::move(sy), "#e00", 1.6);
    body += p.render("fig-likelihood-" + n);
  }
  return figure("fig-likelihood", "3. Shift-likelihood map (white: high)", body);
}

const ThumbnailSample* nearestThumbnail(const std::vector<ThumbnailSample>& thumbs,
                                        std::int64_t ns) {
  const ThumbnailSample* best = nullptr;
  std::int64_t best_gap = std::numeric_limits<std::int64_t>::max();
  for (const ThumbnailSample& t : thumbs) {
    const std::int64_t gap = std::abs(t.timestamp_ns - ns);
    if (gap < best_gap) {
      best_gap = gap;
      best = &t;
    }
  }
  return best;
}

std::string img(const ThumbnailSample* t, const std::string& alt) {
  if (t == nullptr || t->jpeg_base64.empty()) {
    return "<div class=\"missing\">no thumbnail</div>";
  }
  return "<img alt=\"" + escapeXml(alt) + "\" src=\"data:image/jpeg;base64," + t->jpeg_base64 +
         "\">";
}

// 4. Thumbnails: replay frames beside the teach frames they were paired with.
std::string thumbnailFigure(const FlightLogData& d) {
  std::string body;
  for (const Segment* s : replays(d)) {
    if (s->thumbnails.empty()) {
      continue;
    }
    // Estimates whose frame has a thumbnail (thumbnails come every thumbnail_step frames).
    std::vector<const EstimateSample*> candidates;
    for (const EstimateSample& e : s->estimates) {
      if (e.is_estimate) {
        const ThumbnailSample* t = nearestThumbnail(s->thumbnails, e.timestamp_ns);
        if (t != nullptr && t->timestamp_ns == e.timestamp_ns) {
          candidates.push_back(&e);
        }
      }
    }
    if (candidates.empty()) {
      for (const EstimateSample& e : s->estimates) {
        if (e.is_estimate) {
          candidates.push_back(&e);
        }
      }
    }
    if (candidates.empty()) {
      continue;
    }
    const Segment* teach =
        s->teach_segment >= 0 ? &d.segments[static_cast<std::size_t>(s->teach_segment)] : nullptr;
    constexpr std::size_t kCount = 8;
    const std::size_t count = std::min(kCount, candidates.size());
    std::string replay_row, teach_row, caption_row;
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t index = count == 1 ? 0 : k * (candidates.size() - 1) / (count - 1);
      const EstimateSample& e = *candidates[index];
      const ThumbnailSample* rt = nearestThumbnail(s->thumbnails, e.timestamp_ns);
      const ThumbnailSample* tt = nullptr;
      // The route's teach vector k is the teach's k-th change vector (selection_index counts
      // the frames before the first vector too): known only when the teach began in the log.
      if (teach != nullptr && teach->started_in_log && e.teach_index >= 0 &&
          static_cast<std::size_t>(e.teach_index) < teach->change_vector_ns.size()) {
        tt = nearestThumbnail(teach->thumbnails,
                              teach->change_vector_ns[static_cast<std::size_t>(e.teach_index)]);
      }
      replay_row += "<td>" + img(rt, "replay frame at " + num(e.distance_m, 2) + " m") + "</td>";
      teach_row += "<td>" + img(tt, "teach frame " + std::to_string(e.teach_index)) + "</td>";
      caption_row += "<td data-replay-distance-m=\"" +
                     num(rt != nullptr ? rt->distance_m : kNaN, 4) + "\" data-teach-distance-m=\"" +
                     num(tt != nullptr ? tt->distance_m : kNaN, 4) + "\">" + num(e.distance_m, 2) +
                     " m<br>s = " + std::to_string(e.shift_columns) + ", teach #" +
                     std::to_string(e.teach_index) + "</td>";
    }
    body += "<table class=\"thumbs\" id=\"fig-thumbnails-" + std::to_string(s->number) +
            "\">\n<tr><th>replay " + std::to_string(s->number) + "</th>" + replay_row +
            "</tr>\n<tr><th>teach</th>" + teach_row + "</tr>\n<tr><th></th>" + caption_row +
            "</tr>\n</table>\n";
  }
  return figure("fig-thumbnails", "4. Replay frames beside their teach frames", body);
}

// 5. Commands and drift estimates against distance.
std::string commandsFigure(const FlightLogData& d) {
  std::string body;
  for (const Segment* s : replays(d)) {
    const std::string n = std::to_string(s->number);
    std::vector<double> cx, cw;
    for (const CommandSample& c : s->commands) {
      cx.push_back(c.distance_m);
      cw.push_back(c.angular_radps);
    }
    std::vector<double> ex, et, ey;
    for (const EstimateSample& e : s->estimates) {
      if (e.is_estimate) {
        ex.push_back(e.distance_m);
        et.push_back(e.delta_theta_deg);
        ey.push_back(e.delta_y_m);
      }
    }
    if (cx.empty() && ex.empty()) {
      continue;
    }
    if (!cx.empty()) {
      SvgPlot p(PlotFrame{720, 220, 64, 16, 28, 44, "Replay " + n + ": angular velocity command",
                          "replay distance (m)", "angular (rad/s, + = left)"});
      p.addLine("angular_radps", std::move(cx), std::move(cw), replayColor(s->number), 1.2);
      body += p.render("fig-commands-" + n + "-angular");
    }
    if (!ex.empty()) {
      SvgPlot pt(PlotFrame{720, 220, 64, 16, 28, 44, "Replay " + n + ": heading drift estimate",
                           "replay distance (m)", "Δθ (deg, + = left)"});
      pt.addLine("Δθ", ex, std::move(et), "#8c564b", 1.2);
      body += pt.render("fig-commands-" + n + "-delta-theta");
      SvgPlot py(PlotFrame{720, 220, 64, 16, 28, 44, "Replay " + n + ": lateral drift estimate",
                           "replay distance (m)", "Δy (m, + = left)"});
      py.addLine("Δy", std::move(ex), std::move(ey), "#17becf", 1.2);
      body += py.render("fig-commands-" + n + "-delta-y");
    }
  }
  return figure("fig-commands", "5. Commands and drift estimates against distance", body);
}

std::string modeColor(const std::string& mode) {
  if (mode == "teaching") {
    return std::string(kTeachColor);
  }
  if (mode == "replaying") {
    return std::string(kReplayColors[0]);
  }
  if (mode == "paused") {
    return "#bcbd22";
  }
  if (mode == "fault") {
    return "#000";
  }
  return "#c7c7c7";
}

// 6. Modes and faults against time.
std::string timelineFigure(const FlightLogData& d) {
  if (d.modes.empty() && d.faults.empty()) {
    return figure("fig-timeline", "6. Modes and faults against time", "");
  }
  std::vector<std::string> kinds;
  for (const FaultSpan& f : d.faults) {
    if (std::find(kinds.begin(), kinds.end(), f.kind) == kinds.end()) {
      kinds.push_back(f.kind);
    }
  }
  std::vector<std::pair<double, std::string>> rows{{0.0, "mode"}};
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    rows.emplace_back(-1.0 - static_cast<double>(i), kinds[i]);
  }
  const int height = 120 + 26 * static_cast<int>(kinds.size());
  SvgPlot p(
      PlotFrame{720, height, 110, 16, 28, 44, "Modes and faults", "time since log start (s)", ""});
  const double t0 = static_cast<double>(d.start_ns);
  p.setXRange(niceRange({0.0, (static_cast<double>(d.end_ns) - t0) / kNsPerS}, 6));
  p.setYRange({-static_cast<double>(kinds.size()) - 0.5, 0.5});
  p.setYCategories(rows);
  std::vector<std::string> legend;
  for (const ModeSpan& m : d.modes) {
    p.addBar((static_cast<double>(m.start_ns) - t0) / kNsPerS,
             (static_cast<double>(m.end_ns) - t0) / kNsPerS, -0.35, 0.35, modeColor(m.mode),
             m.mode + (m.reason.empty() ? "" : " (" + m.reason + ")"));
    if (std::find(legend.begin(), legend.end(), m.mode) == legend.end()) {
      legend.push_back(m.mode);
      p.addLegendEntry(m.mode, modeColor(m.mode));
    }
  }
  for (const FaultSpan& f : d.faults) {
    const auto row =
        static_cast<double>(std::find(kinds.begin(), kinds.end(), f.kind) - kinds.begin());
    p.addBar((static_cast<double>(f.start_ns) - t0) / kNsPerS,
             (static_cast<double>(f.end_ns) - t0) / kNsPerS, -1.0 - row - 0.35, -1.0 - row + 0.35,
             "#e377c2", f.message);
  }
  if (!d.faults.empty()) {
    p.addLegendEntry("fault active", "#e377c2");
  }
  return figure("fig-timeline", "6. Modes and faults against time", p.render("fig-timeline-svg"));
}

std::string row(const std::string& key, const std::string& value, const std::string& id = "",
                std::optional<double> data_value = std::nullopt) {
  std::string td = "<td";
  if (!id.empty()) {
    td += " id=\"" + id + "\"";
  }
  if (data_value) {
    td += " data-value=\"" + num(*data_value, 9) + "\"";
  }
  return "<tr><th>" + escapeXml(key) + "</th>" + td + ">" + escapeXml(value) + "</td></tr>\n";
}

/// The "table.key = value" lines of a TOML text (a scenario or a divsd config), comments
/// dropped: the run's parameters at a glance. Not a TOML parser: arrays of tables and
/// multi-line values are shown as their first line.
std::vector<std::pair<std::string, std::string>> tomlParameters(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::string table;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      end = text.size();
    }
    std::string line = text.substr(start, end - start);
    start = end + 1;
    const auto trim = [](std::string v) {
      const std::size_t a = v.find_first_not_of(" \t\r");
      const std::size_t b = v.find_last_not_of(" \t\r");
      return a == std::string::npos ? std::string() : v.substr(a, b - a + 1);
    };
    line = trim(line);
    if (line.empty() || line[0] == '#') {
      continue;
    }
    if (line[0] == '[') {
      const std::size_t close = line.find(']');
      table = trim(line.substr(
          line.find_first_not_of('['),
          close == std::string::npos ? std::string::npos : close - line.find_first_not_of('[')));
      continue;
    }
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) {
      continue;
    }
    const std::string key = trim(line.substr(0, eq));
    std::string value = trim(line.substr(eq + 1));
    if (!value.empty() && value[0] == '"') {
      const std::size_t q = value.find('"', 1);
      value = q == std::string::npos ? value : value.substr(0, q + 1);
    } else if (const std::size_t hash = value.find('#'); hash != std::string::npos) {
      value = trim(value.substr(0, hash));
    }
    out.emplace_back(table.empty() ? key : table + "." + key, value);
  }
  return out;
}

// 7. Summary.
std::string summary(const FlightLogData& d) {
  std::string s = "<section id=\"summary-section\"><h2>7. Summary</h2>\n<table id=\"summary\">\n";
  s += row("log", d.path.string());
  s += row("program", d.program.empty() ? "(unknown)" : d.program, "summary-program");
  for (const auto& [name, map] : d.metadata) {
    for (const auto& [key, value] : map) {
      if (value.find('\n') == std::string::npos) {
        s += row(name + "." + key, value);
      }
    }
  }
  s += row("log duration", num(static_cast<double>(d.end_ns - d.start_ns) / kNsPerS, 2) + " s");
  s += row("messages", std::to_string(d.message_count));
  for (const Segment& seg : d.segments) {
    const std::string prefix = segmentName(seg);
    const std::string idp = (seg.kind == Segment::Kind::kTeach ? "teach-" : "replay-") +
                            std::to_string(seg.number) + "-";
    const double distance = seg.odometry.empty() ? 0.0 : seg.odometry.back().distance_m;
    s += "<tr class=\"segment\"><th colspan=\"2\">" + escapeXml(prefix) +
         (seg.started_in_log ? "" : " (started before the log)") + "</th></tr>\n";
    s += row(prefix + ": start", num(static_cast<double>(seg.start_ns - d.start_ns) / kNsPerS, 2) +
                                     " s after the log start");
    s += row(prefix + ": duration",
             num(static_cast<double>(seg.end_ns - seg.start_ns) / kNsPerS, 2) + " s",
             idp + "duration-s", static_cast<double>(seg.end_ns - seg.start_ns) / kNsPerS);
    s += row(prefix + ": odometry distance", num(distance, 3) + " m", idp + "distance-m", distance);
    if (!seg.end_reason.empty()) {
      s += row(prefix + ": ended", seg.end_reason);
    }
    if (seg.kind == Segment::Kind::kReplay) {
      const auto estimates = std::count_if(seg.estimates.begin(), seg.estimates.end(),
                                           [](const EstimateSample& e) { return e.is_estimate; });
      s += row(prefix + ": estimates", std::to_string(estimates));
      if (!seg.ground_truth.empty()) {
        const GroundTruthSample& last = seg.ground_truth.back();
        double max_lat = 0.0;
        double max_head = 0.0;
        for (const GroundTruthSample& g : seg.ground_truth) {
          max_lat = std::max(max_lat, std::abs(g.lateral_error_m));
          max_head = std::max(max_head, std::abs(g.heading_error_deg));
        }
        s += row(prefix + ": final lateral error (true)", num(last.lateral_error_m, 4) + " m",
                 idp + "final-lateral-error-m", last.lateral_error_m);
        s += row(prefix + ": final heading error (true)", num(last.heading_error_deg, 3) + " deg",
                 idp + "final-heading-error-deg", last.heading_error_deg);
        s += row(prefix + ": max |lateral error| (true)", num(max_lat, 4) + " m",
                 idp + "max-lateral-error-m", max_lat);
        s += row(prefix + ": max |heading error| (true)", num(max_head, 3) + " deg",
                 idp + "max-heading-error-deg", max_head);
      }
    }
  }
  if (!d.capture_to_command_us.empty()) {
    s += "<tr class=\"segment\"><th colspan=\"2\">loop timing (" + std::to_string(d.loop_ticks) +
         " ticks)</th></tr>\n";
    s += row("capture → command p50", num(percentile(d.capture_to_command_us, 0.5), 0) + " µs");
    s += row("capture → command p99", num(percentile(d.capture_to_command_us, 0.99), 0) + " µs");
    s += row("capture → command max", num(percentile(d.capture_to_command_us, 1.0), 0) + " µs");
  }
  if (!d.faults.empty()) {
    s += row("faults raised", std::to_string(d.faults.size()));
  }
  if (d.undecodable_messages > 0) {
    s += row("undecodable messages (skipped)", std::to_string(d.undecodable_messages));
  }
  s += "<tr class=\"segment\"><th colspan=\"2\">messages per channel</th></tr>\n";
  for (const auto& [topic, count] : d.message_counts) {
    s += row(topic, std::to_string(count));
  }
  s += "</table>\n";
  for (const auto& [name, map] : d.metadata) {
    for (const auto& [key, value] : map) {
      if (key.size() > 5 && key.substr(key.size() - 5) == ".toml") {
        s += "<h3>Parameters (" + escapeXml(key) + ")</h3>\n<table class=\"parameters\" id=\"" +
             escapeXml("parameters-" + name) + "\">\n";
        for (const auto& [k, v] : tomlParameters(value)) {
          s += row(k, v);
        }
        s += "</table>\n";
      }
    }
  }
  for (const auto& [name, map] : d.metadata) {
    for (const auto& [key, value] : map) {
      if (value.find('\n') != std::string::npos) {
        s += "<details><summary>" + escapeXml(name + ": " + key) + "</summary><pre>" +
             escapeXml(value) + "</pre></details>\n";
      }
    }
  }
  return s + "</section>\n";
}

constexpr std::string_view kStyle = R"(
body { font-family: sans-serif; margin: 1.5em; color: #222; max-width: 1200px; }
h1 { font-size: 1.4em; } h2 { font-size: 1.1em; margin-top: 1.6em; }
section.figure svg { display: block; margin: 0.4em 0; }
table { border-collapse: collapse; font-size: 0.9em; }
#summary th, #summary td, table.parameters th, table.parameters td { border: 1px solid #ccc; padding: 2px 8px; text-align: left; }
#summary tr.segment th { background: #eee; }
table.thumbs td { text-align: center; font-size: 0.8em; padding: 2px; }
table.thumbs img { width: 120px; image-rendering: pixelated; }
.missing { width: 120px; color: #999; }
.empty { color: #999; }
pre { background: #f6f6f6; padding: 0.5em; }
)";

}  // namespace

std::string renderReportHtml(const FlightLogData& d) {
  std::string title = "divsnav flight log: " + d.path.filename().string();
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
      escapeXml(title) + "</title>\n<style>" + std::string(kStyle) +
      "</style>\n</head>\n<body>\n<h1>" + escapeXml(title) + "</h1>\n";
  html += pathsFigure(d);
  html += shiftFigure(d);
  html += likelihoodFigure(d);
  html += thumbnailFigure(d);
  html += commandsFigure(d);
  html += timelineFigure(d);
  html += summary(d);
  html += "</body>\n</html>\n";
  return html;
}

std::optional<std::string> writeFileAtomically(const std::filesystem::path& path,
                                               const std::string& content) {
  const std::filesystem::path temp =
      path.parent_path() / ("." + path.filename().string() + ".partial-" +
                            std::to_string(static_cast<long long>(getpid())));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return "cannot write " + temp.string();
    }
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(temp, ec);
      return "cannot write " + temp.string() + " (disk full?)";
    }
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    std::filesystem::remove(temp, ec);
    return "cannot rename into " + path.string() + ": " + ec.message();
  }
  return std::nullopt;
}

}  // namespace divsnav::review
