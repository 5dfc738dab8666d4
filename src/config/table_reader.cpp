#include "divsnav/config/table_reader.h"

#include <fstream>
#include <sstream>
#include <utility>

namespace divsnav::config {

int lineOf(const toml::node& node) {
  return static_cast<int>(node.source().begin.line);
}

namespace {

// "a", "a or b", "a, b or c"
std::string listOf(std::span<const std::string_view> spellings) {
  std::string out;
  for (std::size_t i = 0; i < spellings.size(); ++i) {
    if (i > 0) {
      out += i + 1 == spellings.size() ? " or " : ", ";
    }
    out += spellings[i];
  }
  return out;
}

}  // namespace

// toml++ reports syntax errors by exception; this is the edge where they become an Error.
std::optional<toml::table> parse(std::string_view text, Diagnostics& diagnostics) {
  try {
    return toml::parse(text, diagnostics.source());
  } catch (const toml::parse_error& e) {
    diagnostics.fail(static_cast<int>(e.source().begin.line), std::string(e.description()));
    return std::nullopt;
  }
}

std::optional<toml::table> parseFile(Diagnostics& diagnostics) {
  std::ifstream in(diagnostics.source(), std::ios::binary);
  if (!in) {
    diagnostics.failWithoutLine("cannot open the file");
    return std::nullopt;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), diagnostics);
}

TableReader::TableReader(const toml::table& table, std::string name, Diagnostics& diagnostics)
    : table_(table), name_(std::move(name)), diagnostics_(diagnostics) {}

void TableReader::number(std::string_view key, double& out, double min, double max) {
  const toml::node* node = take(key);
  if (node == nullptr) {
    return;
  }
  std::optional<double> v;
  if (auto i = node->value_exact<std::int64_t>()) {
    v = static_cast<double>(*i);
  } else if (auto f = node->value_exact<double>()) {
    v = *f;
  }
  if (!v) {
    fail(*node, std::string(key) + " must be a number");
    return;
  }
  if (!(*v >= min && *v <= max)) {  // NaN fails too
    std::ostringstream m;
    m << key << " = " << *v << " is outside [" << min << ", " << max << "]";
    fail(*node, m.str());
    return;
  }
  out = *v;
}

void TableReader::integer(std::string_view key, int& out, std::int64_t min, std::int64_t max) {
  const toml::node* node = take(key);
  if (node == nullptr) {
    return;
  }
  auto i = node->value_exact<std::int64_t>();
  if (!i) {
    fail(*node, std::string(key) + " must be an integer");
    return;
  }
  if (*i < min || *i > max) {
    std::ostringstream m;
    m << key << " = " << *i << " is outside [" << min << ", " << max << "]";
    fail(*node, m.str());
    return;
  }
  out = static_cast<int>(*i);
}

void TableReader::nonNegative(std::string_view key, std::uint64_t& out) {
  const toml::node* node = take(key);
  if (node == nullptr) {
    return;
  }
  auto i = node->value_exact<std::int64_t>();
  if (!i || *i < 0) {
    fail(*node, std::string(key) + " must be a non-negative integer");
    return;
  }
  out = static_cast<std::uint64_t>(*i);
}

// Only TOML's true and false: 0 and 1 are refused, so that a typo cannot flip a switch.
void TableReader::boolean(std::string_view key, bool& out) {
  const toml::node* node = take(key);
  if (node == nullptr) {
    return;
  }
  auto b = node->value_exact<bool>();
  if (!b) {
    fail(*node, std::string(key) + " must be true or false");
    return;
  }
  out = *b;
}

std::optional<std::string> TableReader::text(std::string_view key) {
  const toml::node* node = take(key);
  if (node == nullptr) {
    return std::nullopt;
  }
  auto s = node->value_exact<std::string>();
  if (!s) {
    fail(*node, std::string(key) + " must be a string");
  }
  return s;
}

std::optional<std::size_t> TableReader::choice(std::string_view key,
                                               std::span<const std::string_view> spellings) {
  const toml::node* node = take(key);
  if (node == nullptr) {
    return std::nullopt;
  }
  if (auto s = node->value_exact<std::string>()) {
    for (std::size_t i = 0; i < spellings.size(); ++i) {
      if (spellings[i] == *s) {
        return i;
      }
    }
  }
  fail(*node, std::string(key) + " must be " + listOf(spellings));
  return std::nullopt;
}

// The descriptors' ranges are doubles; integer parameters' bounds are whole numbers.
void TableReader::param(const core::ParamInfo& info, int& out) {
  integer(info.name, out, static_cast<std::int64_t>(info.min), static_cast<std::int64_t>(info.max));
}

void TableReader::param(const core::ParamInfo& info, double& out) {
  number(info.name, out, info.min, info.max);
}

void TableReader::param(const core::ParamInfo& info, bool& out) {
  boolean(info.name, out);
}

const toml::node* TableReader::take(std::string_view key) {
  if (!ok()) {
    return nullptr;
  }
  const toml::node* node = table_.get(key);
  if (node != nullptr) {
    used_.emplace(key);
  }
  return node;
}

void TableReader::finish() {
  if (!ok()) {
    return;
  }
  for (auto&& [key, node] : table_) {
    if (used_.find(key.str()) == used_.end()) {
      diagnostics_.fail(static_cast<int>(key.source().begin.line),
                        "unknown key " + name_ + "." + std::string(key.str()));
      return;
    }
  }
}

void TableReader::fail(const toml::node& node, const std::string& message) {
  diagnostics_.fail(lineOf(node), name_ + "." + message);
}

void TableReader::failAtTable(const std::string& message) {
  diagnostics_.fail(line(), message);
}

int TableReader::line() const {
  return lineOf(table_);
}

}  // namespace divsnav::config
