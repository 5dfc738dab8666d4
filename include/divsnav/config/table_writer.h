#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>

#include "divsnav/core/param_info.h"

namespace divsnav::config {

/// \brief Writes one parameter table as TOML, each key preceded by comments with its
/// description, kind, range and unit (what `--print-config` shows).
///
/// Numbers are written so that TableReader reads back exactly the value written (shortest
/// round-trip form; reals always as TOML floats). Thread safety: none; one thread per instance.
class TableWriter {
 public:
  /// \param[in] name the table's name: the text starts with "[name]"
  explicit TableWriter(std::string_view name);

  void param(const core::ParamInfo& info, int value);
  void param(const core::ParamInfo& info, double value);
  void param(const core::ParamInfo& info, bool value);
  /// \brief An enumerated parameter, spelt info.spellings[value].
  template <typename Enum>
  requires std::is_enum_v<Enum>
  void param(const core::ParamInfo& info, Enum value) {
    enumeration(info, static_cast<std::size_t>(value));
  }

  /// \return the TOML text written so far
  [[nodiscard]] const std::string& text() const { return text_; }

 private:
  void enumeration(const core::ParamInfo& info, std::size_t index);
  void entry(const core::ParamInfo& info, std::string_view kind, const std::string& value);

  std::string text_;
};

/// \brief The table \a name with every parameter \a for_each lists, as TOML.
///
/// \a for_each is called with a visitor and must pass it to the parameter set's forEach…Param(),
/// e.g. `[&](auto&& visit) { core::forEachParam(params, visit); }`.
template <typename ForEach>
[[nodiscard]] std::string writeParams(std::string_view name, ForEach&& for_each) {
  TableWriter writer(name);
  for_each(
      [&writer](const core::ParamInfo& info, const auto& value) { writer.param(info, value); });
  return writer.text();
}

}  // namespace divsnav::config
