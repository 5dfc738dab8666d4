#include "divsnav/nav/nav_params.h"

#include <cstddef>
#include <sstream>
#include <type_traits>

namespace divsnav::nav {

std::optional<std::string> validate(const NavParams& params) {
  std::optional<std::string> error;
  forEachNavParam(params, [&](const core::ParamInfo& info, const auto& value) {
    using Value = std::decay_t<decltype(value)>;
    if (error) {
      return;
    }
    if constexpr (std::is_enum_v<Value>) {
      if (toString(value) == "?") {
        error = "control." + std::string(info.name) + " has an unknown value";
      }
    } else if constexpr (!std::is_same_v<Value, bool>) {
      const auto v = static_cast<double>(value);
      if (!(v >= info.min && v <= info.max)) {
        std::ostringstream out;
        out << "control." << info.name << " = " << v << " is outside [" << info.min << ", "
            << info.max << "] " << info.unit;
        error = out.str();
      }
    }
  });
  if (!error && params.correction_turn_rate_radps >= params.pause_turn_rate_radps &&
      params.mode == ControlMode::kContinuous && !params.stabilize) {
    error =
        "control.correction_turn_rate must be below control.pause_turn_rate without "
        "stabilisation, or the corrections would pause estimation";
  }
  return error;
}

// kControlModeNames is indexed by the enumerator's value: ControlMode keeps its implicit values.
std::string_view toString(ControlMode mode) {
  const auto index = static_cast<std::size_t>(mode);
  return index < kControlModeNames.size() ? kControlModeNames[index] : "?";
}

bool fromString(std::string_view text, ControlMode& mode) {
  for (std::size_t i = 0; i < kControlModeNames.size(); ++i) {
    if (text == kControlModeNames[i]) {
      mode = static_cast<ControlMode>(i);
      return true;
    }
  }
  return false;
}

}  // namespace divsnav::nav
