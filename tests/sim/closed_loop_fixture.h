#pragma once

// Teach and replay one scenario text in the simulated world, for the closed-loop tests.

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/scenario.h"

namespace divsnav::sim::test {

/// What one teach and replay left behind; teach and replay are empty after a failure (which
/// the call has reported as a test failure).
struct Traversal {
  std::optional<TeachResult> teach;
  std::optional<ReplayResult> replay;
  RunMetrics metrics;
};

/// Parses \a text (named test.toml), generates its world, teaches and replays it.
inline Traversal teachAndReplay(const std::string& text) {
  Traversal out;
  std::string error;
  const auto scenario = parseScenario(text, "test.toml", &error);
  EXPECT_TRUE(scenario.has_value()) << error;
  const auto world = scenario ? ClosedLoop::makeWorld(*scenario, &error) : std::nullopt;
  EXPECT_TRUE(!scenario || world.has_value()) << error;
  TraversalOptions options;
  options.keep_shift_vectors = false;
  if (world) {
    out.teach = ClosedLoop::teach(*scenario, *world, options, &error);
    EXPECT_TRUE(out.teach.has_value()) << error;
  }
  if (out.teach) {
    out.replay = ClosedLoop::replay(*scenario, *world, *out.teach, options, &error);
    EXPECT_TRUE(out.replay.has_value()) << error;
  }
  if (out.replay) {
    out.metrics = ClosedLoop::metrics(*out.teach, *out.replay);
  }
  return out;
}

}  // namespace divsnav::sim::test
