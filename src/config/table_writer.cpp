#include "divsnav/config/table_writer.h"

#include <array>
#include <charconv>
#include <string>

namespace divsnav::config {
namespace {

// Shortest text that reads back as the same double (std::to_chars); a whole number gets ".0" so
// that TOML reads a float, not an integer.
std::string realText(double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), result.ptr);
  if (text.find_first_of(".eEn") == std::string::npos) {
    text += ".0";
  }
  return text;
}

// Range bounds as a reader would write them: 255, not 255.0.
std::string boundText(double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return {buffer.data(), result.ptr};
}

// Appends, not "literal" + std::string: GCC 12 warns falsely (-Wrestrict) on that operator+.
std::string quoted(std::string_view text) {
  std::string out(1, '"');
  out.append(text).push_back('"');
  return out;
}

// "integer in [1, 255]"
std::string rangeText(std::string_view kind, const core::ParamInfo& info) {
  std::string out(kind);
  out.append(" in [").append(boundText(info.min)).append(", ").append(boundText(info.max));
  out.push_back(']');
  return out;
}

}  // namespace

TableWriter::TableWriter(std::string_view name) {
  text_.append("[").append(name).append("]\n");
}

void TableWriter::param(const core::ParamInfo& info, int value) {
  entry(info, rangeText("integer", info), std::to_string(value));
}

void TableWriter::param(const core::ParamInfo& info, double value) {
  entry(info, rangeText("real", info), realText(value));
}

void TableWriter::param(const core::ParamInfo& info, bool value) {
  entry(info, "true or false", value ? "true" : "false");
}

void TableWriter::enumeration(const core::ParamInfo& info, std::size_t index) {
  std::string kind = "one of ";
  for (std::size_t i = 0; i < info.spellings.size(); ++i) {
    kind.append(i > 0 ? ", " : "").append(quoted(info.spellings[i]));
  }
  // An enumerator without a spelling cannot be written as a valid value; write it as a string
  // that the reader refuses, rather than a different value.
  const std::string value =
      index < info.spellings.size() ? quoted(info.spellings[index]) : quoted("?");
  entry(info, kind, value);
}

// # description
// # kind [unit]
// name = value
// (blank line)
void TableWriter::entry(const core::ParamInfo& info, std::string_view kind,
                        const std::string& value) {
  text_.append("# ").append(info.description).append("\n# ").append(kind);
  if (!info.unit.empty()) {
    text_.append(" ").append(info.unit);
  }
  text_.append("\n").append(info.name).append(" = ").append(value).append("\n\n");
}

}  // namespace divsnav::config
