#include "divsnav/review/report_html.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <string_view>
#include <system_error>
#include <vector>

#include "divsnav/log/base64.h"
#include "divsnav/log/jpeg_encoder.h"
#include "divsnav/review/figures.h"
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
  // printf's %.*f, which std::to_chars with a precision is specified to equal.
  std::array<char, 400> buf{};
  const std::to_chars_result r =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
  std::string s(buf.data(), r.ec == std::errc{} ? r.ptr : buf.data());
  return s;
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
  return R"(<section class="figure" id=")" + id + "\">\n<h2>" + escapeXml(title) + "</h2>\n" +
         (body.empty() ? "<p class=\"empty\">No data for this figure in the log.</p>\n" : body) +
         "</section>\n";
}

// 1. Paths seen from above.
std::string pathsFigure(const FlightLogData& d) {
  std::string body;
  SvgPlot odo(PlotFrame{560, 420, 64, 16, 28, 48,
                        "Odometry, each phase from its own start (teach dashed)", "x (m)",
                        "y (m)"});
  odo.setEqualAspect(true);
  bool any = false;
  for (const Segment& s : d.segments) {
    if (s.odometry.empty()) {
      continue;
    }
    std::vector<double> x;
    std::vector<double> y;
    for (const OdometrySample& o : s.odometry) {
      x.push_back(o.pose.x_m);
      y.push_back(o.pose.y_m);
    }
    const bool teach = s.kind == Segment::Kind::kTeach;
    odo.addLine(segmentName(s), std::move(x), std::move(y),
                teach ? std::string(kTeachColor) : replayColor(s.number), teach ? 2.0 : 1.5,
                teach);  // Fig. 12: the teach dashed, the replays solid
    any = true;
  }
  if (any) {
    body += odo.render("fig-paths-odometry");
  }
  SvgPlot truth(PlotFrame{560, 420, 64, 16, 28, 48, "Ground truth, world frame (teach dashed)",
                          "x (m)", "y (m)"});
  truth.setEqualAspect(true);
  bool any_truth = false;
  for (const Segment& s : d.segments) {
    if (s.ground_truth.empty()) {
      continue;
    }
    std::vector<double> x;
    std::vector<double> y;
    for (const GroundTruthSample& g : s.ground_truth) {
      x.push_back(g.pose.x_m);
      y.push_back(g.pose.y_m);
    }
    const bool teach = s.kind == Segment::Kind::kTeach;
    truth.addLine("true " + segmentName(s), std::move(x), std::move(y),
                  teach ? std::string(kTeachColor) : replayColor(s.number), teach ? 2.0 : 1.5,
                  teach);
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
    std::vector<double> x;
    std::vector<double> shift;
    std::vector<double> conf;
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

// 3. The shift-likelihood map (Fig. 5) with the selected shift, per replay.
std::string likelihoodFigure(const FlightLogData& d) {
  std::string body;
  for (const Segment* s : replays(d)) {
    std::vector<double> sx;
    std::vector<double> sy;
    for (const EstimateSample& e : s->estimates) {
      if (e.is_estimate && std::isfinite(e.distance_m)) {
        sx.push_back(e.distance_m);
        sy.push_back(e.shift_columns);
      }
    }
    const std::string n = std::to_string(s->number);
    if (const auto p = likelihoodPlot(
            "Replay " + n + ": shift likelihood S (each vector normalised; white: high)", s->shifts,
            std::move(sx), std::move(sy))) {
      body += p->render("fig-likelihood-" + n);
    }
  }
  return figure("fig-likelihood", "3. Shift-likelihood map with the selected shift (Fig. 5)", body);
}

template <typename Sample>
const Sample* nearestInTime(const std::vector<Sample>& samples, std::int64_t ns) {
  const Sample* best = nullptr;
  std::int64_t best_gap = std::numeric_limits<std::int64_t>::max();
  for (const Sample& t : samples) {
    const std::int64_t gap = std::abs(t.timestamp_ns - ns);
    if (gap < best_gap) {
      best_gap = gap;
      best = &t;
    }
  }
  return best;
}

/// The teach change image whose teach_index is nearest \a teach_index (not every teach frame
/// has one logged); nullptr when none has a teach_index.
const ChangeImageSample* nearestByTeachIndex(const std::vector<ChangeImageSample>& images,
                                             int teach_index) {
  const ChangeImageSample* best = nullptr;
  int best_gap = std::numeric_limits<int>::max();
  for (const ChangeImageSample& c : images) {
    if (c.teach_index < 0) {
      continue;
    }
    const int gap = std::abs(c.teach_index - teach_index);
    if (gap < best_gap) {
      best_gap = gap;
      best = &c;
    }
  }
  return best;
}

std::string missing(const std::string& what) {
  return "<div class=\"missing\">" + escapeXml(what) + "</div>";
}

std::string img(const ThumbnailSample* t, const std::string& alt) {
  if (t == nullptr || t->jpeg_base64.empty()) {
    return missing("no thumbnail");
  }
  return R"(<img class="frame" alt=")" + escapeXml(alt) + "\" src=\"data:image/jpeg;base64," +
         t->jpeg_base64 + "\">";
}

/// A change image (mono8, white: change) as an inline JPEG; a note when it is absent or its
/// pixels do not match its size.
std::string changeImg(const ChangeImageSample* c, const std::string& alt, log::JpegEncoder& jpeg) {
  if (c == nullptr) {
    return missing("no change image");
  }
  const auto pixels = log::decodeBase64(c->pixels_base64);
  if (c->width_px <= 0 || c->height_px <= 0 || !pixels ||
      pixels->size() !=
          static_cast<std::size_t>(c->width_px) * static_cast<std::size_t>(c->height_px)) {
    return missing("damaged change image");
  }
  std::string b64;
  if (!jpeg.encode(pixels->data(), c->width_px, c->height_px, 90, b64)) {
    return missing("change image not encodable");
  }
  return R"(<img class="change" alt=")" + escapeXml(alt) + "\" src=\"data:image/jpeg;base64," +
         b64 + "\">";
}

/// A moment of a replay shown in the strip: an estimate (or, in a replay without estimates,
/// a logged change image).
struct Pairing {
  std::int64_t timestamp_ns = 0;
  double distance_m = 0.0;
  int teach_index = -1;
  std::optional<int> shift_columns;
};

/// About 8 pairings evenly spaced along \a s: estimates whose frame has a change image logged,
/// else whose frame has a thumbnail, else any estimate; without estimates, its change images.
std::vector<Pairing> chosenPairings(const Segment& s) {
  std::vector<std::int64_t> with_change;
  std::vector<std::int64_t> with_thumb;
  for (const ChangeImageSample& c : s.change_images) {
    with_change.push_back(c.timestamp_ns);
  }
  for (const ThumbnailSample& t : s.thumbnails) {
    with_thumb.push_back(t.timestamp_ns);
  }
  std::sort(with_change.begin(), with_change.end());
  std::sort(with_thumb.begin(), with_thumb.end());
  std::vector<Pairing> candidates;
  for (const std::vector<std::int64_t>* times : {&with_change, &with_thumb}) {
    for (const EstimateSample& e : s.estimates) {
      if (e.is_estimate && std::binary_search(times->begin(), times->end(), e.timestamp_ns)) {
        candidates.push_back({e.timestamp_ns, e.distance_m, e.teach_index, e.shift_columns});
      }
    }
    if (!candidates.empty()) {
      break;
    }
  }
  if (candidates.empty()) {
    for (const EstimateSample& e : s.estimates) {
      if (e.is_estimate) {
        candidates.push_back({e.timestamp_ns, e.distance_m, e.teach_index, e.shift_columns});
      }
    }
  }
  if (candidates.empty()) {
    for (const ChangeImageSample& c : s.change_images) {
      candidates.push_back({c.timestamp_ns, c.distance_m, c.teach_index, std::nullopt});
    }
  }
  constexpr std::size_t kCount = 8;
  const std::size_t count = std::min(kCount, candidates.size());
  std::vector<Pairing> out;
  for (std::size_t k = 0; k < count; ++k) {
    out.push_back(candidates[count == 1 ? 0 : k * (candidates.size() - 1) / (count - 1)]);
  }
  return out;
}

// 4. The replay frames and change images beside the teach's they were paired with (Figs. 2e, 9).
std::string thumbnailFigure(const FlightLogData& d) {
  std::string body;
  log::JpegEncoder jpeg;
  for (const Segment* s : replays(d)) {
    const std::vector<Pairing> pairings = chosenPairings(*s);
    if (pairings.empty()) {
      continue;
    }
    const Segment* teach =
        s->teach_segment >= 0 ? &d.segments[static_cast<std::size_t>(s->teach_segment)] : nullptr;
    const bool frames = !s->thumbnails.empty() || (teach != nullptr && !teach->thumbnails.empty());
    const bool changes =
        !s->change_images.empty() || (teach != nullptr && !teach->change_images.empty());
    std::string replay_row;
    std::string teach_row;
    std::string replay_change_row;
    std::string teach_change_row;
    std::string caption_row;
    for (const Pairing& p : pairings) {
      const ThumbnailSample* rt = nearestInTime(s->thumbnails, p.timestamp_ns);
      const ThumbnailSample* tt = nullptr;
      // The teach frame of the route's teach vector p.teach_index (by the teach vectors'
      // teach_index; in an older log the teach_index-th vector of a teach begun in the log).
      if (teach != nullptr) {
        if (const auto at = teachVectorTimeNs(*teach, p.teach_index)) {
          tt = nearestInTime(teach->thumbnails, *at);
        }
      }
      const ChangeImageSample* rc = nearestInTime(s->change_images, p.timestamp_ns);
      const int teach_index =
          rc != nullptr && rc->teach_index >= 0 ? rc->teach_index : p.teach_index;
      const ChangeImageSample* tc = teach != nullptr && teach_index >= 0
                                        ? nearestByTeachIndex(teach->change_images, teach_index)
                                        : nullptr;
      replay_row += "<td>" + img(rt, "replay frame at " + num(p.distance_m, 2) + " m") + "</td>";
      teach_row += "<td>" + img(tt, "teach frame " + std::to_string(p.teach_index)) + "</td>";
      replay_change_row +=
          "<td>" + changeImg(rc, "replay change image at " + num(p.distance_m, 2) + " m", jpeg) +
          (rc != nullptr ? "<br>" + num(rc->distance_m, 2) + " m" : std::string()) + "</td>";
      teach_change_row += "<td data-teach-change-index=\"" +
                          std::to_string(tc != nullptr ? tc->teach_index : -1) + "\">" +
                          changeImg(tc, "teach change image " + std::to_string(teach_index), jpeg) +
                          (tc != nullptr ? "<br>teach #" + std::to_string(tc->teach_index) + ", " +
                                               num(tc->distance_m, 2) + " m"
                                         : std::string()) +
                          "</td>";
      caption_row += "<td data-replay-distance-m=\"" +
                     num(rt != nullptr ? rt->distance_m : kNaN, 4) + "\" data-teach-distance-m=\"" +
                     num(tt != nullptr ? tt->distance_m : kNaN, 4) + "\">" + num(p.distance_m, 2) +
                     " m<br>" +
                     (p.shift_columns ? "s = " + std::to_string(*p.shift_columns) + ", " : "") +
                     "teach #" + std::to_string(p.teach_index) + "</td>";
    }
    const std::string n = std::to_string(s->number);
    if (teach == nullptr) {
      body += "<p class=\"note\">Replay " + n + ": its teach" +
              (s->route.empty() ? std::string() : " (route " + escapeXml(s->route) + ")") +
              " is not in this log: no teach column.</p>\n";
    } else {
      body += "<p class=\"note\">Replay " + n + " against " + escapeXml(segmentName(*teach)) +
              (teach->route.empty() ? std::string() : " (route " + escapeXml(teach->route) + ")") +
              ".</p>\n";
    }
    body += R"(<table class="thumbs" id="fig-thumbnails-)" + n + "\">\n";
    if (frames) {
      body += "<tr class=\"replay-frame\"><th>replay " + n + " frame</th>";
      body += replay_row;
      body += "</tr>\n<tr class=\"teach-frame\"><th>teach frame</th>";
      body += teach_row;
      body += "</tr>\n";
    }
    if (changes) {
      body +=
          "<tr class=\"replay-change\"><th>replay " + n + " change image<br>(white: change)</th>";
      body += replay_change_row;
      body += "</tr>\n<tr class=\"teach-change\"><th>nearest teach change image</th>";
      body += teach_change_row;
      body += "</tr>\n";
    }
    body += "<tr class=\"caption\"><th>replay distance, shift, teach vector</th>" + caption_row +
            "</tr>\n</table>\n";
    if (!frames) {
      body += "<p class=\"note\">No frame thumbnails (/camera/thumbnail) for replay " + n +
              " in the log.</p>\n";
    }
    if (!changes) {
      body += "<p class=\"note\">No change images (/divs/change_image) for replay " + n +
              " in the log.</p>\n";
    }
  }
  return figure("fig-thumbnails",
                "4. Replay frames and change images beside the teach's they were paired with",
                body);
}

// 5. Commands and drift estimates against distance.
std::string commandsFigure(const FlightLogData& d) {
  std::string body;
  for (const Segment* s : replays(d)) {
    const std::string n = std::to_string(s->number);
    std::vector<double> cx;
    std::vector<double> cv;
    std::vector<double> cw;
    for (const CommandSample& c : s->commands) {
      cx.push_back(c.distance_m);
      cv.push_back(c.linear_mps);
      cw.push_back(c.angular_radps);
    }
    std::vector<double> ex;
    std::vector<double> et;
    std::vector<double> ey;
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
      SvgPlot pv(PlotFrame{720, 200, 64, 16, 28, 44, "Replay " + n + ": linear velocity command",
                           "replay distance (m)", "linear (m/s)"});
      pv.addLine("linear_mps", cx, std::move(cv), replayColor(s->number), 1.2);
      body += pv.render("fig-commands-" + n + "-linear");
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
    return figure("fig-timeline", "6. Modes, route events and faults against time", "");
  }
  std::vector<std::string> kinds;
  for (const FaultSpan& f : d.faults) {
    if (std::find(kinds.begin(), kinds.end(), f.kind) == kinds.end()) {
      kinds.push_back(f.kind);
    }
  }
  const bool routes = !d.route_events.empty();
  std::vector<std::pair<double, std::string>> rows{{0.0, "mode"}};
  if (routes) {
    rows.emplace_back(1.0, "route");
  }
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    rows.emplace_back(-1.0 - static_cast<double>(i), kinds[i]);
  }
  const int height = 120 + 26 * static_cast<int>(kinds.size() + (routes ? 1 : 0));
  SvgPlot p(PlotFrame{720, height, 110, 16, 28, 44, "Modes, route events and faults",
                      "time since log start (s)", ""});
  const auto t0 = static_cast<double>(d.start_ns);
  const double duration_s = (static_cast<double>(d.end_ns) - t0) / kNsPerS;
  p.setXRange(niceRange({0.0, duration_s}, 6));
  p.setYRange({-static_cast<double>(kinds.size()) - 0.5, routes ? 1.5 : 0.5});
  p.setYCategories(rows);
  // A route event: a thin mark (0.4 % of the log) at its time, its event and route as title.
  const double mark_s = std::max(duration_s * 0.004, 1e-3);
  for (const RouteEvent& e : d.route_events) {
    const double at = (static_cast<double>(e.timestamp_ns) - t0) / kNsPerS;
    const std::string color = e.event == "teach_failed"         ? "#000"
                              : e.event.rfind("replay", 0) == 0 ? std::string(kReplayColors[0])
                                                                : std::string(kTeachColor);
    p.addBar(at, at + mark_s, 0.65, 1.35, color, e.event + ": " + e.route);
  }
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
  return figure("fig-timeline", "6. Modes, route events and faults against time",
                p.render("fig-timeline-svg"));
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
    const auto trim = [](const std::string& v) {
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
    std::string full_key = table;
    if (!full_key.empty()) {
      full_key += '.';
    }
    full_key += key;
    out.emplace_back(std::move(full_key), value);
  }
  return out;
}

/// What the metadata record \a name's TOML is: divsd writes its effective configuration as
/// "config", divs-sim and `divsd --sim` their scenario as "scenario".
std::string parametersTitle(const std::string& name) {
  if (name == "config") {
    return "divsd's effective configuration";
  }
  if (name == "scenario") {
    return "the simulator's scenario";
  }
  return name;
}

// 7. Summary.
std::string summary(const FlightLogData& d) {
  std::string s = "<section id=\"summary-section\"><h2>7. Summary</h2>\n<table id=\"summary\">\n";
  s += row("log", d.path.string());
  s += row("program", d.program.empty() ? "(unknown)" : d.program, "summary-program");
  for (const auto& [name, map] : d.metadata) {
    for (const auto& [key, value] : map) {
      if (value.find('\n') == std::string::npos) {
        std::string full_key = name;
        full_key += '.';
        full_key += key;
        s += row(full_key, value);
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
    s += R"(<tr class="segment"><th colspan="2">)" + escapeXml(prefix) +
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
    if (!seg.route.empty()) {
      s += row(prefix + ": route", seg.route, idp + "route");
    }
    for (const RouteEvent& e : seg.route_events) {
      if (e.event == "teach_saved" || e.event == "replay_started") {
        s += row(prefix + ": " + e.event, std::to_string(e.frames) + " frames, " +
                                              num(e.length_m, 2) + " m" +
                                              (e.complete ? "" : " (incomplete)"));
      } else if (e.event == "teach_failed") {
        s += row(prefix + ": teach_failed", "the route was not saved");
      }
    }
    if (seg.kind == Segment::Kind::kReplay) {
      s += row(prefix + ": paired with",
               seg.teach_segment >= 0
                   ? segmentName(d.segments[static_cast<std::size_t>(seg.teach_segment)])
                   : std::string("(its teach is not in this log)"),
               idp + "teach");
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
    s += R"(<tr class="segment"><th colspan="2">loop timing ()" + std::to_string(d.loop_ticks) +
         " ticks)</th></tr>\n";
    s += row("capture → command p50", num(percentile(d.capture_to_command_us, 0.5), 0) + " µs");
    s += row("capture → command p99", num(percentile(d.capture_to_command_us, 0.99), 0) + " µs");
    s += row("capture → command max", num(percentile(d.capture_to_command_us, 1.0), 0) + " µs");
  }
  if (!d.wake_late_us.empty()) {
    s += row("wake-up lateness p50", num(percentile(d.wake_late_us, 0.5), 0) + " µs");
    s += row("wake-up lateness p99", num(percentile(d.wake_late_us, 0.99), 0) + " µs");
    s += row("wake-up lateness max", num(percentile(d.wake_late_us, 1.0), 0) + " µs");
    s += row("overruns (periods missed)", std::to_string(d.loop_overruns));
  }
  if (!d.faults.empty()) {
    s += row("faults raised", std::to_string(d.faults.size()));
  }
  if (d.undecodable_messages > 0) {
    s += row("undecodable messages (skipped)", std::to_string(d.undecodable_messages));
  }
  if (!d.route_events.empty()) {
    s += "<tr class=\"segment\"><th colspan=\"2\">route events (/daemon/route)</th></tr>\n";
    for (const RouteEvent& e : d.route_events) {
      s +=
          row(num(static_cast<double>(e.timestamp_ns - d.start_ns) / kNsPerS, 2) + " s: " + e.event,
              e.route + (e.event == "teach_saved" || e.event == "replay_started"
                             ? ", " + std::to_string(e.frames) + " frames, " + num(e.length_m, 2) +
                                   " m" + (e.complete ? "" : " (incomplete)")
                             : std::string()));
    }
  } else if (!d.route_metadata.empty()) {
    s += "<tr class=\"segment\"><th colspan=\"2\">route records (metadata)</th></tr>\n";
    for (const auto& m : d.route_metadata) {
      std::string text;
      for (const auto& [k, v] : m) {
        if (!text.empty()) {
          text += ", ";
        }
        text += k;
        text += " = ";
        text += v;
      }
      s += row("route", text);
    }
  }
  s += "<tr class=\"segment\"><th colspan=\"2\">messages per channel</th></tr>\n";
  for (const auto& [topic, count] : d.message_counts) {
    s += row(topic, std::to_string(count));
  }
  s += "</table>\n";
  for (const auto& [name, map] : d.metadata) {
    for (const auto& [key, value] : map) {
      if (key.size() > 5 && key.substr(key.size() - 5) == ".toml") {
        s += "<h3>Parameters: " + escapeXml(parametersTitle(name)) + " (" + escapeXml(key) +
             ")</h3>\n<table class=\"parameters\" id=\"" + escapeXml("parameters-" + name) +
             "\">\n";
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
        std::string title = name;
        title += ": ";
        title += key;
        s += "<details><summary>" + escapeXml(title) + "</summary><pre>" + escapeXml(value) +
             "</pre></details>\n";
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
table.thumbs th { font-size: 0.8em; text-align: right; padding-right: 6px; }
table.thumbs img.change { border: 1px solid #888; }
.missing { width: 120px; color: #999; }
.note { font-size: 0.9em; margin: 0.2em 0; }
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

}  // namespace divsnav::review
