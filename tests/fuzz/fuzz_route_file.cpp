// Fuzz target: the route file decoder (src/daemon/route_file.cpp). Any input must either decode
// into a route that keeps the decoder's promises and writes back into a file that decodes to
// the same frames, or be refused with one line. Each input is tried as given (where the CRCs
// refuse nearly every mutation) and with its CRCs recomputed, to reach the checks behind them.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "divsnav/daemon/route_file.h"

namespace {

using divsnav::daemon::decodeRoute;
using divsnav::daemon::LoadedRoute;

bool sameFrame(const divsnav::nav::RouteFrameRecord& a, const divsnav::nav::RouteFrameRecord& b) {
  if (a.time_s != b.time_s || a.distance_m != b.distance_m || a.x_m != b.x_m || a.y_m != b.y_m ||
      a.theta_rad != b.theta_rad || a.linear_mps != b.linear_mps ||
      a.angular_radps != b.angular_radps || a.has_vector != b.has_vector) {
    return false;
  }
  if (!a.has_vector) {
    return true;
  }
  if (a.vector_time_s != b.vector_time_s || a.vector_distance_m != b.vector_distance_m ||
      a.scale != b.scale || a.ground_scale != b.ground_scale) {
    return false;
  }
  for (int i = 0; i < a.bins; ++i) {
    if (a.codes[static_cast<std::size_t>(i)] != b.codes[static_cast<std::size_t>(i)]) {
      return false;
    }
  }
  for (int i = 0; i < a.ground_bins; ++i) {
    if (a.ground_codes[static_cast<std::size_t>(i)] !=
        b.ground_codes[static_cast<std::size_t>(i)]) {
      return false;
    }
  }
  return true;
}

void check(const std::vector<std::uint8_t>& image) {
  std::string error;
  const auto loaded = decodeRoute(image, &error);
  if (!loaded) {
    if (error.empty() || error.find('\n') != std::string::npos) {
      std::abort();  // a refusal is one line
    }
    return;
  }
  const divsnav::nav::Route& route = loaded->route;
  if (route.empty() || route.profileSize() > image.size() || !route.recordable()) {
    std::abort();  // never more frames than the file has bytes
  }
  const auto distances = route.profileDistance_m();
  for (std::size_t i = 0; i < distances.size(); ++i) {
    if (!std::isfinite(distances[i]) || (i > 0 && distances[i] < distances[i - 1])) {
      std::abort();  // finite, non-decreasing distances
    }
  }
  // A decoded route writes back into a file that decodes to the same frames (and start view).
  std::string again_error;
  const auto again = decodeRoute(divsnav::daemon::encodeRoute(route, loaded->meta), &again_error);
  if (!again || again->route.profileSize() != route.profileSize() ||
      again->meta.complete != loaded->meta.complete ||
      again->meta.created_unix_ns != loaded->meta.created_unix_ns ||
      again->meta.start_view.valid() != loaded->meta.start_view.valid() ||
      again->meta.start_view.pixels != loaded->meta.start_view.pixels) {
    std::abort();
  }
  for (std::size_t i = 0; i < route.profileSize(); ++i) {
    if (!sameFrame(route.record(i), again->route.record(i))) {
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> image(data, data + size);
  check(image);
  divsnav::daemon::resealRouteImage(image);
  check(image);
  return 0;
}
