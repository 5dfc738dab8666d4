#include "divsnav/nav/nav_params.h"

#include <sstream>

namespace divsnav::nav {

std::optional<std::string> validate(const NavParams& params) {
  std::optional<std::string> error;
  forEachNavParam(params, [&](const NavParamInfo& info, const auto& value) {
    if (error) {
      return;
    }
    const double v = static_cast<double>(value);
    if (!(v >= info.min && v <= info.max)) {
      std::ostringstream out;
      out << "control." << info.name << " = " << v << " is outside [" << info.min << ", "
          << info.max << "] " << info.unit;
      error = out.str();
    }
  });
  if (!error && params.correction_turn_rate_radps >= params.pause_turn_rate_radps &&
      params.mode == ControlMode::kContinuous && params.stabilize == 0) {
    error =
        "control.correction_turn_rate must be below control.pause_turn_rate without "
        "stabilisation, or the corrections would pause estimation";
  }
  return error;
}

std::string_view toString(ControlMode mode) {
  switch (mode) {
    case ControlMode::kOpenLoop:
      return "open_loop";
    case ControlMode::kPaper:
      return "paper";
    case ControlMode::kContinuous:
      return "continuous";
  }
  return "?";
}

bool fromString(std::string_view text, ControlMode& mode) {
  for (ControlMode m : {ControlMode::kOpenLoop, ControlMode::kPaper, ControlMode::kContinuous}) {
    if (text == toString(m)) {
      mode = m;
      return true;
    }
  }
  return false;
}

}  // namespace divsnav::nav
