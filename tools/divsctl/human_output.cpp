#include "human_output.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <string_view>
#include <system_error>
#include <vector>

namespace divsnav::divsctl {

namespace {

using nlohmann::json;

std::string compact(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

// A string value as is, other values as compact JSON, missing as "?".
std::string text(const json& object, std::string_view key) {
  if (!object.is_object()) {
    return "?";
  }
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) {
    return "?";
  }
  if (it->is_string()) {
    return it->get<std::string>();
  }
  return compact(*it);
}

// A number with \a decimals, or "?".
std::string number(const json& object, std::string_view key, int decimals) {
  if (!object.is_object()) {
    return "?";
  }
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number()) {
    return "?";
  }
  const double x = it->get<double>();
  if (!std::isfinite(x)) {
    return "?";
  }
  // printf's %.*f, which std::to_chars with a precision is specified to equal.
  std::array<char, 400> buffer{};
  const std::to_chars_result written = std::to_chars(buffer.data(), buffer.data() + buffer.size(),
                                                     x, std::chars_format::fixed, decimals);
  return {buffer.data(), written.ec == std::errc{} ? written.ptr : buffer.data()};
}

const json* member(const json& object, std::string_view key) {
  if (!object.is_object()) {
    return nullptr;
  }
  const auto it = object.find(key);
  return it == object.end() || it->is_null() ? nullptr : &*it;
}

}  // namespace

std::string formatStatus(const json& status) {
  std::string out;
  out += "mode: " + text(status, "mode") + "\n";
  const json* route = member(status, "route");
  if (route == nullptr) {
    out += "route: none\n";
  } else {
    out += "route: " + (route->is_string() ? route->get<std::string>() : compact(*route)) + " (" +
           number(status, "progress_m", 2) + " / " + number(status, "route_length_m", 2) + " m)\n";
  }
  if (const json* e = member(status, "estimate"); e != nullptr) {
    out += "estimate: shift " + number(*e, "shift_columns", 2) + " columns, confidence " +
           number(*e, "confidence", 2) + ", heading " + number(*e, "delta_theta_deg", 2) +
           " deg, lateral " + number(*e, "delta_y_m", 3) + " m, teach frame " +
           text(*e, "teach_index") + "\n";
  } else {
    out += "estimate: none\n";
  }
  const json* faults = member(status, "faults");
  if (faults == nullptr || !faults->is_array() || faults->empty()) {
    out += "faults: none\n";
  } else {
    out += "faults:\n";
    for (const auto& f : *faults) {
      out += "  " + text(f, "kind") + " since " + number(f, "since_s", 1) +
             " s: " + text(f, "reason") + "\n";
    }
  }
  if (const json* f = member(status, "last_fault"); f != nullptr) {
    out += "last fault: " + text(*f, "kind") + ": " + text(*f, "reason") + " (zero command after " +
           number(*f, "zero_command_after_ms", 1) + " ms)\n";
  }
  if (const json* l = member(status, "loop"); l != nullptr) {
    out += "loop: " + number(*l, "rate_hz", 1) + " Hz, jitter p99 " +
           number(*l, "period_jitter_p99_us", 0) + " us, max " +
           number(*l, "period_jitter_max_us", 0) + " us, " + text(*l, "overruns") +
           " overruns, capture-to-command p99 " + number(*l, "capture_to_command_p99_us", 0) +
           " us\n";
  }
  if (const json* s = member(status, "sim"); s != nullptr) {
    const json* done = member(*s, "operator_done");
    out += "sim: lateral error " + number(*s, "lateral_error_m", 3) + " m, heading error " +
           number(*s, "heading_error_deg", 2) + " deg, along-track error " +
           number(*s, "along_track_error_m", 3) + " m, operator " +
           (done != nullptr && done->is_boolean() && done->get<bool>() ? "done" : "driving") + "\n";
  }
  return out;
}

std::string formatRouteList(const json& routes) {
  const json* list = &routes;
  // Accept a bare list or an object holding it under "routes".
  if (routes.is_object() && routes.contains("routes")) {
    list = &routes.at("routes");
  }
  if (!list->is_array()) {
    return formatObject(routes);
  }
  if (list->empty()) {
    return "no routes\n";
  }
  const std::vector<std::string> header = {"NAME", "LENGTH_M", "FRAMES", "CREATED", "COMPLETE"};
  std::vector<std::vector<std::string>> rows;
  rows.push_back(header);
  for (const auto& r : *list) {
    const json* complete = member(r, "complete");
    rows.push_back(
        {text(r, "name"), number(r, "length_m", 2), text(r, "frames"), text(r, "created"),
         complete == nullptr || !complete->is_boolean() ? "?"
                                                        : (complete->get<bool>() ? "yes" : "no")});
  }
  std::vector<std::size_t> widths(header.size(), 0);
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      widths[i] = std::max(widths[i], row[i].size());
    }
  }
  std::string out;
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t i = 0; i < row.size(); ++i) {
      line += row[i];
      if (i + 1 < row.size()) {
        line.append(widths[i] - row[i].size() + 2, ' ');
      }
    }
    out += line + "\n";
  }
  return out;
}

std::string formatObject(const json& value) {
  if (!value.is_object()) {
    return compact(value) + "\n";
  }
  std::string out;
  for (const auto& [key, item] : value.items()) {
    out += key + ": " + (item.is_string() ? item.get<std::string>() : compact(item)) + "\n";
  }
  return out;
}

std::string formatAction(const json& result) {
  if (result.is_object()) {
    const auto it = result.find("message");
    if (it != result.end() && it->is_string()) {
      return it->get<std::string>() + "\n";
    }
  }
  return {};
}

}  // namespace divsnav::divsctl
