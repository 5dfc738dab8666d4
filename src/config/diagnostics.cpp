#include "divsnav/config/diagnostics.h"

#include <utility>

namespace divsnav::config {

Diagnostics::Diagnostics(std::string source) : source_(std::move(source)) {}

void Diagnostics::fail(int line, const std::string& message) {
  if (!error_) {
    error_ = Error{source_ + ":" + std::to_string(line) + ": " + message};
  }
}

void Diagnostics::failWithoutLine(const std::string& message) {
  if (!error_) {
    error_ = Error{source_ + ": " + message};
  }
}

}  // namespace divsnav::config
