#include "divsnav/core/params.h"

#include <array>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <type_traits>

namespace divsnav::core {
namespace {

// The spellings are arrays indexed by the enumerator's value (params.h), so the enumerations
// keep their implicit values 0, 1, 2, … in declaration order.
template <typename Enum, std::size_t N>
std::string_view enumToString(Enum value, const std::array<std::string_view, N>& names) {
  const auto index = static_cast<std::size_t>(value);
  return index < N ? names[index] : "?";
}

template <typename Enum, std::size_t N>
bool enumFromString(std::string_view text, Enum& value,
                    const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == text) {
      value = static_cast<Enum>(i);
      return true;
    }
  }
  return false;
}

}  // namespace

std::string_view toString(OtsuRegion value) {
  return enumToString(value, kOtsuRegionNames);
}
std::string_view toString(ShiftSelection value) {
  return enumToString(value, kShiftSelectionNames);
}
std::string_view toString(CorrespondenceMode value) {
  return enumToString(value, kCorrespondenceModeNames);
}
bool fromString(std::string_view text, OtsuRegion& value) {
  return enumFromString(text, value, kOtsuRegionNames);
}
bool fromString(std::string_view text, ShiftSelection& value) {
  return enumFromString(text, value, kShiftSelectionNames);
}
bool fromString(std::string_view text, CorrespondenceMode& value) {
  return enumFromString(text, value, kCorrespondenceModeNames);
}

std::optional<std::string> validate(const DivsParams& params) {
  std::optional<std::string> error;
  forEachParam(params, [&error](const ParamInfo& info, const auto& value) {
    using Value = std::decay_t<decltype(value)>;
    if (error) {
      return;
    }
    if constexpr (std::is_enum_v<Value>) {
      if (toString(value) == "?") {
        error = "divs." + std::string(info.name) + " has an unknown value";
      }
    } else {
      const auto v = static_cast<double>(value);
      if (!std::isfinite(v) || v < info.min || v > info.max) {
        std::ostringstream out;
        out << "divs." << info.name << " = " << v << " is out of range [" << info.min << ", "
            << info.max << "] " << info.unit << " (" << info.description << ")";
        error = out.str();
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
  if (scaled_height > kMaxImageRows) {
    return "image height " + std::to_string(height) + " with downscale " +
           std::to_string(params.downscale) + " leaves more than " + std::to_string(kMaxImageRows) +
           " rows";
  }
  if (scaled_width < params.bins) {
    return "image width " + std::to_string(width) + " with downscale " +
           std::to_string(params.downscale) + " leaves " + std::to_string(scaled_width) +
           " columns, fewer than divs.d = " + std::to_string(params.bins) + " bins";
  }
  return std::nullopt;
}

}  // namespace divsnav::core
