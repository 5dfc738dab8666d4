#pragma once

#include <span>
#include <string_view>
#include <type_traits>

namespace divsnav::core {

/// \brief What a parameter holds; each kind has one C++ type (see paramKindOf()).
enum class ParamKind {
  kInteger,  ///< int, within [min, max]
  kReal,     ///< double, within [min, max]
  kBool,     ///< bool
  kEnum,     ///< an enum class, spelt as one of ParamInfo::spellings
};

/// \brief Description of one parameter: the single declaration that validation, configuration
/// files and tools read.
///
/// Descriptors are literal values built by the forEach…Param() visitors; they point at string
/// literals and static arrays only, so they can be copied freely and outlive the visit.
/// Thread safety: immutable, safe to share.
struct ParamInfo {
  std::string_view name;  ///< key in configuration files
  std::string_view unit;  ///< unit of numbers ("" when dimensionless, bools and enums)
  ParamKind kind = ParamKind::kReal;
  double min = 0.0;  ///< inclusive lower bound (kInteger, kReal)
  double max = 0.0;  ///< inclusive upper bound (kInteger, kReal)
  std::string_view description;
  /// kEnum: the accepted spellings, indexed by the enumerator's value; empty otherwise.
  std::span<const std::string_view> spellings;

  /// \brief An integer parameter within [\a min_value, \a max_value] \a unit.
  static constexpr ParamInfo integer(std::string_view name, std::string_view unit, double min_value,
                                     double max_value, std::string_view description) {
    return {name, unit, ParamKind::kInteger, min_value, max_value, description, {}};
  }
  /// \brief A real parameter within [\a min_value, \a max_value] \a unit.
  static constexpr ParamInfo real(std::string_view name, std::string_view unit, double min_value,
                                  double max_value, std::string_view description) {
    return {name, unit, ParamKind::kReal, min_value, max_value, description, {}};
  }
  /// \brief An on/off parameter.
  static constexpr ParamInfo boolean(std::string_view name, std::string_view description) {
    return {name, "", ParamKind::kBool, 0.0, 1.0, description, {}};
  }
  /// \brief An enumerated parameter spelt as one of \a spellings.
  static constexpr ParamInfo enumeration(std::string_view name,
                                         std::span<const std::string_view> spellings,
                                         std::string_view description) {
    return {name, "", ParamKind::kEnum, 0.0, 0.0, description, spellings};
  }
};

/// \brief The kind whose values a parameter field of type \a T holds.
template <typename T>
constexpr ParamKind paramKindOf() {
  if constexpr (std::is_same_v<T, bool>) {
    return ParamKind::kBool;
  } else if constexpr (std::is_same_v<T, int>) {
    return ParamKind::kInteger;
  } else if constexpr (std::is_same_v<T, double>) {
    return ParamKind::kReal;
  } else {
    static_assert(std::is_enum_v<T>, "parameters are int, double, bool or an enum");
    return ParamKind::kEnum;
  }
}

}  // namespace divsnav::core
