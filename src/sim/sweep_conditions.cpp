#include "divsnav/sim/sweep_conditions.h"

#include <algorithm>
#include <array>

namespace divsnav::sim {

namespace {

constexpr double kNominalLateral_m = 0.05;
constexpr double kNominalHeading_deg = 1.0;
constexpr double kConditionLateral_m = 0.10;
constexpr double kConditionHeading_deg = 2.0;

constexpr std::array kConditions = {
    SweepCondition{"nominal", "as taught", kNominalLateral_m, kNominalHeading_deg},
    SweepCondition{"dim", "illumination x0.5, gamma 0.7", kConditionLateral_m,
                   kConditionHeading_deg},
    SweepCondition{"bright", "illumination x2, gamma 1.4", kConditionLateral_m,
                   kConditionHeading_deg},
    SweepCondition{"moving", "3 moving objects", kConditionLateral_m, kConditionHeading_deg},
    SweepCondition{"removed", "20 % of the landscape removed", kConditionLateral_m,
                   kConditionHeading_deg},
    SweepCondition{"wheel_radius", "2 % wheel-radius error", kConditionLateral_m,
                   kConditionHeading_deg},
    SweepCondition{"wheel_difference", "1 % left/right radius difference", kConditionLateral_m,
                   kConditionHeading_deg},
    SweepCondition{"noise", "camera noise sigma 4", kConditionLateral_m, kConditionHeading_deg},
};

}  // namespace

std::span<const SweepCondition> sweepConditions() {
  return kConditions;
}

const SweepCondition* findSweepCondition(std::string_view name) {
  const auto* it = std::find_if(kConditions.begin(), kConditions.end(),
                                [name](const SweepCondition& c) { return c.name == name; });
  return it == kConditions.end() ? nullptr : &*it;
}

void applySweepCondition(const SweepCondition& condition, Scenario& scenario) {
  Conditions& replay = scenario.replay_conditions;
  const std::string_view name = condition.name;
  if (name == "dim") {
    replay.illumination_gain = 0.5;
    replay.gamma = 0.7;
  } else if (name == "bright") {
    replay.illumination_gain = 2.0;
    replay.gamma = 1.4;
  } else if (name == "moving") {
    replay.moving_objects = 3;
  } else if (name == "removed") {
    replay.removed_objects_fraction = 0.2;
  } else if (name == "wheel_radius") {
    scenario.replay_wheel_radius_error = 0.02;
  } else if (name == "wheel_difference") {
    scenario.replay_wheel_radius_difference = 0.01;
  } else if (name == "noise") {
    replay.noise_sigma = 4.0;
  }
}

}  // namespace divsnav::sim
