#pragma once

#include <toml++/toml.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>

#include "divsnav/config/diagnostics.h"
#include "divsnav/core/param_info.h"

namespace divsnav::config {

/// \brief Parses TOML \a text named diagnostics.source().
/// \return the document, or std::nullopt with "SOURCE:LINE: description" recorded in
/// \a diagnostics. Never throws.
[[nodiscard]] std::optional<toml::table> parse(std::string_view text, Diagnostics& diagnostics);

/// \brief Reads and parses the file diagnostics.source().
/// \return the document, or std::nullopt with "PATH: cannot open the file" or the syntax error
/// recorded in \a diagnostics. Never throws.
[[nodiscard]] std::optional<toml::table> parseFile(Diagnostics& diagnostics);

/// \brief The source line where \a node starts (for "FILE:LINE: message" errors).
[[nodiscard]] int lineOf(const toml::node& node);

/// \brief Reads the keys of one TOML table, checking types and ranges, and remembers which
/// keys were read so that finish() reports every key nobody knows, with its line.
///
/// Errors go to the shared Diagnostics as "SOURCE:LINE: NAME.KEY …". Once it holds an error
/// every read does nothing (reads return std::nullopt or nullptr and leave their output
/// alone), so a caller needs no check between reads. Never throws.
///
/// Thread safety: none; borrows \a table and \a diagnostics, which must outlive it.
class TableReader {
 public:
  /// \param[in] table the table to read
  /// \param[in] name its dotted name, prefixed to keys in messages ("divs" → "divs.w")
  /// \param[in,out] diagnostics where the first error goes
  TableReader(const toml::table& table, std::string name, Diagnostics& diagnostics);

  /// \brief A number (TOML integer or float) within [\a min, \a max] into \a out, if present.
  void number(std::string_view key, double& out, double min, double max);
  /// \brief A TOML integer within [\a min, \a max] into \a out, if present.
  void integer(std::string_view key, int& out, std::int64_t min, std::int64_t max);
  /// \brief A non-negative TOML integer into \a out, if present.
  void nonNegative(std::string_view key, std::uint64_t& out);
  /// \brief A TOML boolean (true or false) into \a out, if present.
  void boolean(std::string_view key, bool& out);
  /// \return the string, or std::nullopt when the key is absent or not a string (an error).
  [[nodiscard]] std::optional<std::string> text(std::string_view key);
  /// \return the index in \a spellings of the string, or std::nullopt when the key is absent
  /// or no spelling matches (an error listing the spellings).
  [[nodiscard]] std::optional<std::size_t> choice(std::string_view key,
                                                  std::span<const std::string_view> spellings);

  /// \brief The parameter \a info describes into \a out, if present; integer and real
  /// parameters are range-checked against the descriptor.
  void param(const core::ParamInfo& info, int& out);
  void param(const core::ParamInfo& info, double& out);
  void param(const core::ParamInfo& info, bool& out);
  /// \brief An enumerated parameter: one of info.spellings, which are indexed by the
  /// enumerator's value.
  template <typename Enum>
  requires std::is_enum_v<Enum>
  void param(const core::ParamInfo& info, Enum& out) {
    if (auto index = choice(info.name, info.spellings)) {
      out = static_cast<Enum>(*index);
    }
  }

  /// \return the node under \a key, marked as read, or nullptr when absent (or after an
  /// error).
  [[nodiscard]] const toml::node* take(std::string_view key);
  /// \brief Records "unknown key NAME.KEY" at its line for the first key (in key order) that
  /// nobody read.
  void finish();
  /// \brief Records "NAME.message" at the line of \a node.
  void fail(const toml::node& node, const std::string& message);
  /// \brief Records \a message as it is, at the line of the table.
  void failAtTable(const std::string& message);

  /// \return the line the table starts on
  [[nodiscard]] int line() const;
  [[nodiscard]] bool ok() const { return diagnostics_.ok(); }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] Diagnostics& diagnostics() { return diagnostics_; }

 private:
  const toml::table& table_;
  std::string name_;
  Diagnostics& diagnostics_;
  std::set<std::string, std::less<>> used_;
};

/// \brief Reads every parameter a descriptor visitor lists from \a reader.
///
/// \a for_each is called with a visitor and must pass it to the parameter set's forEach…Param(),
/// e.g. `[&](auto&& visit) { core::forEachParam(params, visit); }`.
template <typename ForEach>
void readParams(TableReader& reader, ForEach&& for_each) {
  for_each([&reader](const core::ParamInfo& info, auto& value) { reader.param(info, value); });
}

/// \brief Reads the table \a table named \a name: every parameter \a for_each lists (see
/// above), then reports the first unknown key.
template <typename ForEach>
void readParams(const toml::table& table, std::string name, Diagnostics& diagnostics,
                ForEach&& for_each) {
  TableReader reader(table, std::move(name), diagnostics);
  readParams(reader, for_each);
  reader.finish();
}

}  // namespace divsnav::config
