#pragma once

// Synthetic routes for the route file and route store tests.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "divsnav/daemon/route_file.h"
#include "divsnav/nav/route.h"

namespace divsnav::daemon::test {

/// Parameters of a route taught with d = \a d, g = \a g on a 640×480 camera.
inline nav::RouteParams routeParams(int d = 50, int g = 32) {
  nav::RouteParams params;
  params.divs.bins = d;
  params.ground.bins = g;
  params.width = 640;
  params.height = 480;
  return params;
}

/// A route of \a frames selected frames with random content, 1.5 cm apart (plus up to 1 mm);
/// the first three and every fifth frame have no vector, as in a teach's first frames or in a
/// turn.
inline void fillRoute(nav::Route& route, std::size_t frames, const nav::RouteParams& params,
                      unsigned seed) {
  const int d = params.divs.bins;
  const int g = params.ground.bins;
  route.reserve(frames, d, g);
  route.setParams(params);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> change(0.0f, 800.0f);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<core::ChangeValue> v(static_cast<std::size_t>(d)), gv(static_cast<std::size_t>(g));
  double distance_m = 0.0;
  for (std::size_t i = 0; i < frames; ++i) {
    if (i > 0) {
      distance_m += 0.015 + 0.001 * unit(rng);
    }
    const double time_s = 0.05 * static_cast<double>(i);
    ASSERT_TRUE(route.appendProfile(
        time_s, distance_m, msg::Pose2{distance_m, 0.1 * unit(rng) - 0.05, 0.2 * unit(rng) - 0.1},
        msg::Twist{0.3, 0.1 * unit(rng) - 0.05}));
    if (i < 3 || i % 5 == 0) {
      continue;
    }
    for (auto& x : v) {
      x = change(rng);
    }
    for (auto& x : gv) {
      x = change(rng);
    }
    ASSERT_TRUE(route.appendVector(time_s, distance_m, v, gv));
  }
}

/// A route of \a frames frames as fillRoute() makes it, with the default d = 50, g = 32.
inline nav::Route makeRoute(std::size_t frames, unsigned seed = 1,
                            const nav::RouteParams& params = routeParams()) {
  nav::Route route;
  fillRoute(route, frames, params, seed);
  return route;
}

/// Meta of a route made with \a params at \a created_unix_ns.
inline RouteMeta makeMeta(const nav::RouteParams& params = routeParams(),
                          std::int64_t created_unix_ns = 1'797'544'200'000'000'000,
                          bool complete = true) {
  RouteMeta meta = makeRouteMeta(params, created_unix_ns);
  meta.complete = complete;
  return meta;
}

/// True when two records hold the same frame (every field; padding ignored).
inline bool sameRecord(const nav::RouteFrameRecord& a, const nav::RouteFrameRecord& b) {
  const auto bits = [](auto x) {
    std::uint64_t out = 0;
    std::memcpy(&out, &x, sizeof x);
    return out;
  };
  return bits(a.time_s) == bits(b.time_s) && bits(a.distance_m) == bits(b.distance_m) &&
         bits(a.x_m) == bits(b.x_m) && bits(a.y_m) == bits(b.y_m) &&
         bits(a.theta_rad) == bits(b.theta_rad) && bits(a.linear_mps) == bits(b.linear_mps) &&
         bits(a.angular_radps) == bits(b.angular_radps) && a.has_vector == b.has_vector &&
         a.bins == b.bins && a.ground_bins == b.ground_bins &&
         (!a.has_vector ||
          (a.selection_index == b.selection_index &&
           bits(a.vector_time_s) == bits(b.vector_time_s) &&
           bits(a.vector_distance_m) == bits(b.vector_distance_m) &&
           bits(a.scale) == bits(b.scale) && bits(a.ground_scale) == bits(b.ground_scale) &&
           std::memcmp(a.codes.data(), b.codes.data(), sizeof(std::uint16_t) * a.bins) == 0 &&
           std::memcmp(a.ground_codes.data(), b.ground_codes.data(),
                       sizeof(std::uint16_t) * a.ground_bins) == 0));
}

/// True when \a b holds the first \a frames frames of \a a exactly (and no more).
inline bool samePrefix(const nav::Route& a, const nav::Route& b, std::size_t frames) {
  if (b.profileSize() != frames || a.profileSize() < frames) {
    return false;
  }
  for (std::size_t i = 0; i < frames; ++i) {
    if (!sameRecord(a.record(i), b.record(i))) {
      return false;
    }
  }
  return true;
}

inline std::vector<std::uint8_t> readBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void writeBytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& data) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
}

}  // namespace divsnav::daemon::test
