#include "divsnav/core/params.h"

#include <cmath>
#include <sstream>
#include <type_traits>

namespace divsnav::core {
namespace {

template <typename Enum>
struct EnumNames;

template <>
struct EnumNames<OtsuRegion> {
  static constexpr std::pair<OtsuRegion, std::string_view> kNames[] = {
      {OtsuRegion::kFull, "full"}, {OtsuRegion::kUpper, "upper"}};
};
template <>
struct EnumNames<ShiftSelection> {
  static constexpr std::pair<ShiftSelection, std::string_view> kNames[] = {
      {ShiftSelection::kHillClimb, "hill_climb"}, {ShiftSelection::kArgmax, "argmax"}};
};
template <>
struct EnumNames<CorrespondenceMode> {
  static constexpr std::pair<CorrespondenceMode, std::string_view> kNames[] = {
      {CorrespondenceMode::kDistance, "distance"},
      {CorrespondenceMode::kTime, "time"},
      {CorrespondenceMode::kIndex, "index"},
      {CorrespondenceMode::kVisual, "visual"}};
};

template <typename Enum>
std::string_view enumToString(Enum value) {
  for (const auto& [v, name] : EnumNames<Enum>::kNames) {
    if (v == value) {
      return name;
    }
  }
  return "?";
}

template <typename Enum>
bool enumFromString(std::string_view text, Enum& value) {
  for (const auto& [v, name] : EnumNames<Enum>::kNames) {
    if (name == text) {
      value = v;
      return true;
    }
  }
  return false;
}

}  // namespace

std::string_view toString(OtsuRegion value) {
  return enumToString(value);
}
std::string_view toString(ShiftSelection value) {
  return enumToString(value);
}
std::string_view toString(CorrespondenceMode value) {
  return enumToString(value);
}
bool fromString(std::string_view text, OtsuRegion& value) {
  return enumFromString(text, value);
}
bool fromString(std::string_view text, ShiftSelection& value) {
  return enumFromString(text, value);
}
bool fromString(std::string_view text, CorrespondenceMode& value) {
  return enumFromString(text, value);
}

std::optional<std::string> validate(const DivsParams& params) {
  std::optional<std::string> error;
  forEachParam(params, [&error](const auto& info, const auto& value) {
    using Info = std::decay_t<decltype(info)>;
    if (error) {
      return;
    }
    if constexpr (std::is_same_v<Info, NumericParamInfo>) {
      const auto v = static_cast<double>(value);
      if (!std::isfinite(v) || v < info.min || v > info.max) {
        std::ostringstream out;
        out << "divs." << info.name << " = " << v << " is out of range [" << info.min << ", "
            << info.max << "] " << info.unit << " (" << info.description << ")";
        error = out.str();
      }
    } else {
      if (toString(value) == "?") {
        error = "divs." + std::string(info.name) + " has an unknown value";
      }
    }
  });
  if (error) {
    return error;
  }
  if (params.correlation_window >= params.bins) {
    return "divs.e = " + std::to_string(params.correlation_window) +
           " must be smaller than divs.d = " + std::to_string(params.bins) +
           " (WINC needs at least one window start, eq. 9)";
  }
  return std::nullopt;
}

std::optional<std::string> validateForImage(const DivsParams& params, int width, int height) {
  if (auto error = validate(params)) {
    return error;
  }
  if (width <= 0 || height <= 0) {
    return "image size " + std::to_string(width) + "x" + std::to_string(height) + " is empty";
  }
  const int scaled_width = width / params.downscale;
  const int scaled_height = height / params.downscale;
  if (scaled_height < 2) {
    return "image height " + std::to_string(height) + " with downscale " +
           std::to_string(params.downscale) +
           " leaves fewer than 2 rows (the change vector uses the upper half)";
  }
  if (scaled_width < params.bins) {
    return "image width " + std::to_string(width) + " with downscale " +
           std::to_string(params.downscale) + " leaves " + std::to_string(scaled_width) +
           " columns, fewer than divs.d = " + std::to_string(params.bins) + " bins";
  }
  return std::nullopt;
}

}  // namespace divsnav::core
