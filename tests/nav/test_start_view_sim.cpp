// The start check on the simulator's pictures (issue 13): the start view taught at the route's
// start under the teach conditions, compared with the view from placements around it under the
// replay conditions (light, gamma, removed objects) of the shipped scenarios. The starts the
// paper's grid uses (±10°, ±0.25 m) must pass; far off, turned away or elsewhere must not.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "divsnav/nav/nav_types.h"
#include "divsnav/nav/start_view.h"
#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/renderer.h"
#include "divsnav/sim/scenario.h"
#include "divsnav/sim/sweep_conditions.h"

namespace divsnav::nav {
namespace {

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

struct Placement {
  double heading_deg = 0.0;  ///< + = left
  double lateral_m = 0.0;    ///< + = left
  double along_m = 0.0;      ///< + = ahead along the route
};

/// A scenario's world rendered at placements relative to its route's start.
class SimViews {
 public:
  /// \a condition: a divs-sim sweep condition applied to the replay ("": none).
  explicit SimViews(const std::string& file, std::string_view condition = "") {
    std::string error;
    auto scenario = sim::loadScenario(std::string(DIVSNAV_SOURCE_DIR) + "/" + file, &error);
    if (!scenario) {
      ADD_FAILURE() << error;
      return;
    }
    scenario_ = *scenario;
    if (!condition.empty()) {
      const sim::SweepCondition* c = sim::findSweepCondition(condition);
      if (c == nullptr) {
        ADD_FAILURE() << "no sweep condition " << condition;
        return;
      }
      sim::applySweepCondition(*c, scenario_);
    }
    auto world = sim::ClosedLoop::makeWorld(scenario_, &error);
    if (!world) {
      ADD_FAILURE() << error;
      return;
    }
    ok_ = teach_.configure(*world, scenario_.camera, scenario_.teach_conditions, &error) &&
          replay_.configure(*world, scenario_.camera, scenario_.replay_conditions, &error);
    EXPECT_TRUE(ok_) << error;
    pixels_.resize(static_cast<std::size_t>(scenario_.camera.width) *
                   static_cast<std::size_t>(scenario_.camera.height));
  }
  [[nodiscard]] bool ok() const { return ok_; }

  /// The view from \a p, under the teach (\a teach) or the replay conditions.
  StartView view(const Placement& p, bool teach) {
    const msg::Pose2 pose =
        compose(msg::Pose2{}, msg::Pose2{p.along_m, p.lateral_m, p.heading_deg * kRadPerDeg});
    sim::Renderer& r = teach ? teach_ : replay_;
    StartView v;
    EXPECT_TRUE(r.render(pose, teach ? 0.0 : 100.0, pixels_));
    core::ImageView image{pixels_.data(), scenario_.camera.width, scenario_.camera.height,
                          scenario_.camera.width};
    EXPECT_TRUE(makeStartView(image, scenario_.camera.hfov_deg, 0, v));
    return v;
  }

 private:
  sim::Scenario scenario_;
  sim::Renderer teach_;
  sim::Renderer replay_;
  std::vector<std::uint8_t> pixels_;
  bool ok_ = false;
};

const std::vector<const char*> kScenarios = {
    "tests/daemon/scenarios/short_corridor.toml", "config/scenarios/corridor_demo.toml",
    "config/scenarios/parking_lateral.toml", "config/scenarios/entrance_heading.toml"};

std::string describe(const Placement& p, const StartMatch& m) {
  char line[160];
  std::snprintf(line, sizeof line,
                "heading %+6.1f deg lateral %+5.2f m along %+5.1f m: score %.3f (runner-up %.3f) "
                "offset %+6.2f deg",
                p.heading_deg, p.lateral_m, p.along_m, m.score, m.runner_up_score,
                m.heading_offset_deg);
  return line;
}

TEST(StartViewSim, TheGridsStartsPassWithTheirHeadingMeasured) {
  const StartCheckParams params;
  const std::vector<Placement> near = {
      {0, 0},      {10, 0},     {-10, 0}, {0, 0.25},    {0, -0.25}, {10, 0.25}, {-10, -0.25},
      {10, -0.25}, {-10, 0.25}, {5, 0.1}, {0, 0, 0.15}, {15, 0},    {-15, 0},   {0, 0, -0.15}};
  for (const char* file : kScenarios) {
    SimViews views(file);
    ASSERT_TRUE(views.ok());
    const StartView start = views.view({}, true);
    for (const Placement& p : near) {
      const StartMatch m = matchStartView(start, views.view(p, false), params.search_deg);
      std::printf("%s  %s\n", file, describe(p, m).c_str());
      EXPECT_FALSE(startRefusal(m, params).has_value())
          << file << ": " << describe(p, m) << ": " << startRefusal(m, params).value_or("");
      if (p.lateral_m == 0.0) {
        // GIVEN an in-place turn THEN the offset is the turn (the views' columns are uniform in
        // azimuth), within a column (~0.94° at 60°).
        EXPECT_NEAR(m.heading_offset_deg, p.heading_deg, 1.0) << file << ": " << describe(p, m);
      } else {
        EXPECT_NEAR(m.heading_offset_deg, p.heading_deg, 6.0) << file << ": " << describe(p, m);
      }
    }
  }
}

/// The worst score of the grid's four corners (±10°, ±0.25 m) under the sweep condition
/// \a condition, in \a file's world; each corner's refusal (if any) in \a refusals.
double worstCorner(const char* file, const char* condition, std::vector<std::string>& refusals) {
  const StartCheckParams params;
  SimViews views(file, condition);
  EXPECT_TRUE(views.ok());
  const StartView start = views.view({}, true);
  double worst = 1.0;
  for (const Placement& p :
       {Placement{10, 0.25}, Placement{-10, -0.25}, Placement{10, -0.25}, Placement{-10, 0.25}}) {
    const StartMatch m = matchStartView(start, views.view(p, false), params.search_deg);
    worst = std::min(worst, m.score);
    if (startRefusal(m, params)) {
      refusals.push_back(std::string(condition) + ", " + file + ": " + describe(p, m));
    }
  }
  std::printf("%-8s %s: the grid's corners score at least %.3f\n", condition, file, worst);
  return worst;
}

TEST(StartViewSim, TheGridsCornersPassUnderDimLightRemovedObjectsAndNoise) {
  // GIVEN the replay under the benchmark sweep's conditions dim (gain 0.5, gamma 0.7), removed
  // (a fifth of the objects gone) and noise (σ 4 grey levels) THEN the grid's corners start
  for (const char* condition : {"dim", "removed", "noise"}) {
    for (const char* file : kScenarios) {
      std::vector<std::string> refusals;
      (void)worstCorner(file, condition, refusals);
      for (const std::string& r : refusals) {
        ADD_FAILURE() << r;
      }
    }
  }
}

/// Not asserted, printed for the record: where the check errs on the side of refusing.
/// "bright" (gain 2, gamma 1.4: much of the picture saturates) leaves the entrance's corners
/// at 0.83–0.85, just below min_score; "moving" (people crossing) scores down to 0.18 at the
/// corners whenever one stands in the view: divsd then compares the median of more views
/// (UnderMovingObjectsTheHeadingGivenToTheFilterIsRight), or retry once the view is clear, or
/// --force.
TEST(StartViewSim, BrightLightAndPeopleInViewArePrinted) {
  for (const char* condition : {"bright", "moving"}) {
    for (const char* file : kScenarios) {
      std::vector<std::string> refusals;
      (void)worstCorner(file, condition, refusals);
      for (const std::string& r : refusals) {
        std::printf("  refused: %s\n", r.c_str());
      }
    }
  }
}

TEST(StartViewSim, FarOffOrTurnedAwayIsRefused) {
  const StartCheckParams params;
  // Turned beyond what the law steers out, facing back, 2 or 3 m to a side, or turned and a
  // metre off.
  const std::vector<Placement> far = {{60, 0},   {-60, 0},  {90, 0},    {-90, 0},  {180, 0},
                                      {35, 0},   {-35, 0},  {0, 2.0},   {0, -2.0}, {0, 3.0},
                                      {0, -3.0}, {30, 1.0}, {-30, -1.0}};
  for (const char* file : kScenarios) {
    SimViews views(file);
    ASSERT_TRUE(views.ok());
    const StartView start = views.view({}, true);
    for (const Placement& p : far) {
      const StartMatch m = matchStartView(start, views.view(p, false), params.search_deg);
      std::printf("%s  %s\n", file, describe(p, m).c_str());
      EXPECT_TRUE(startRefusal(m, params).has_value()) << file << ": " << describe(p, m);
    }
  }
}

/// Not asserted: what the check cannot reliably tell (printed for the record). Along the
/// route the view changes by scale only, and the simulated corridor repeats every 6 m: a robot
/// put down further along the taught line may pass as at its start (the car park 1–6 m on
/// scores 0.87–0.97).
TEST(StartViewSim, WhatItCannotTellIsPrinted) {
  const StartCheckParams params;
  const std::vector<Placement> cases = {{0, 0, 1.0}, {0, 0, 3.0}, {0, 0, -3.0}, {0, 0, 6.0}};
  for (const char* file : kScenarios) {
    SimViews views(file);
    ASSERT_TRUE(views.ok());
    const StartView start = views.view({}, true);
    for (const Placement& p : cases) {
      const StartMatch m = matchStartView(start, views.view(p, false), params.search_deg);
      std::printf("%s  %s  %s\n", file, describe(p, m).c_str(),
                  startRefusal(m, params) ? "refused" : "passes");
    }
  }
}

/// The start check at each start of the sweep's grid (corridor, entrance, parking × seeds 1–8 ×
/// ±2/5/10°, ±0.25 m) under its moving objects (people crossing the start view), as divs-sim
/// starts it: \a check(placement, taught view, the replay's view at time t) for each.
template <typename Check>
void forEachMovingStart(Check&& check) {
  for (const char* preset : {"corridor", "entrance", "parking"}) {
    for (int seed = 1; seed <= 8; ++seed) {
      // GIVEN the sweep's world (its defaults, this preset and seed) and its moving objects
      std::string error;
      auto scenario = sim::parseScenario(std::string("[world]\npreset = \"") + preset +
                                             "\"\nseed = " + std::to_string(seed) + "\n",
                                         "<sweep>", &error);
      ASSERT_TRUE(scenario) << error;
      sim::Scenario s = *scenario;
      sim::applySweepCondition(*sim::findSweepCondition("moving"), s);
      auto world = sim::ClosedLoop::makeWorld(s, &error);
      ASSERT_TRUE(world) << error;
      sim::Renderer teach;
      sim::Renderer replay;
      ASSERT_TRUE(teach.configure(*world, s.camera, s.teach_conditions, &error)) << error;
      ASSERT_TRUE(replay.configure(*world, s.camera, s.replay_conditions, &error)) << error;
      std::vector<std::uint8_t> pixels(static_cast<std::size_t>(s.camera.width) *
                                       static_cast<std::size_t>(s.camera.height));
      const core::ImageView image{pixels.data(), s.camera.width, s.camera.height, s.camera.width};
      StartView start;
      ASSERT_TRUE(teach.render(msg::Pose2{}, 0.0, pixels));
      ASSERT_TRUE(makeStartView(image, s.camera.hfov_deg, 0, start));
      for (const Placement p : std::vector<Placement>{
               {-10, 0}, {-5, 0}, {-2, 0}, {2, 0}, {5, 0}, {10, 0}, {0, -0.25}, {0, 0.25}}) {
        const auto view_at = [&](double time_s) {
          StartView current;
          EXPECT_TRUE(replay.render(msg::Pose2{0.0, p.lateral_m, p.heading_deg * kRadPerDeg},
                                    time_s, pixels));
          EXPECT_TRUE(makeStartView(image, s.camera.hfov_deg, 0, current));
          return current;
        };
        check(std::string(preset) + " seed " + std::to_string(seed), p, start, view_at);
      }
    }
  }
}

/// The drift filter's first reading (control.filter_start_heading) is the start check's heading
/// whenever startHeading_rad() gives one, also for starts forced past a low score. Under the
/// sweep's moving objects (people crossing the start view) the first view's best shift is
/// sometimes a wrong peak 9–19° off, scoring at most 0.31 (right ones from 0.25):
/// heading_min_score keeps those from the filter. The median of start_check.views views
/// (what divsd compares when the first falls short of min_score) has the people gone.
TEST(StartViewSim, UnderMovingObjectsTheHeadingGivenToTheFilterIsRight) {
  const StartCheckParams params;
  int given = 0;
  int starts = 0;
  int median_given = 0;
  int passed = 0;
  int median_passed = 0;
  forEachMovingStart([&](const std::string& where, const Placement& p, const StartView& start,
                         const auto& view_at) {
    // WHEN the replay stands at the start, as divs-sim starts it (0.02 s in)
    const StartMatch m = matchStartView(start, view_at(0.02), params.search_deg);
    // THEN any heading given is the start's: within 3° turned in place (a person in the
    // view shifts the peak by up to 2.4°), within the parallax of a quarter metre aside
    const double tolerance_rad = (p.lateral_m == 0.0 ? 3.0 : 6.0) * kRadPerDeg;
    ++starts;
    passed += startRefusal(m, params) ? 0 : 1;
    if (const std::optional<double> heading_rad = startHeading_rad(m, params)) {
      ++given;
      EXPECT_NEAR(*heading_rad, p.heading_deg * kRadPerDeg, tolerance_rad)
          << where << ": " << describe(p, m);
    }
    // AND the same for the median of the views divsd takes when the first falls short
    // (start_check.views, view_interval apart)
    std::vector<StartView> seen;
    for (int k = 0; k < params.views; ++k) {
      seen.push_back(view_at(0.02 + params.view_interval_s * k));
    }
    StartView median;
    ASSERT_TRUE(medianStartView(seen, median));
    const StartMatch mm = matchStartView(start, median, params.search_deg);
    median_passed += startRefusal(mm, params) ? 0 : 1;
    if (const std::optional<double> heading_rad = startHeading_rad(mm, params)) {
      ++median_given;
      EXPECT_NEAR(*heading_rad, p.heading_deg * kRadPerDeg, tolerance_rad)
          << where << " (median): " << describe(p, mm);
    }
    std::printf("%s %s | median %s\n", where.c_str(), describe(p, m).c_str(),
                describe(p, mm).c_str());
  });
  // AND most starts still give one from the first view (of 192: 149 at the time of writing,
  // none passing), nearly all from the median (190, 122 passing: people walking past)
  std::printf(
      "moving: %d of %d starts give the drift filter a heading, %d pass; the median of "
      "%d views: %d, %d pass\n",
      given, starts, passed, params.views, median_given, median_passed);
  EXPECT_GE(given, starts * 2 / 3);
  EXPECT_GE(median_given, starts * 9 / 10);
  EXPECT_GE(median_passed, starts / 2);
}

}  // namespace
}  // namespace divsnav::nav
