#pragma once

#include <optional>
#include <string>

namespace divsnav::config {

/// \brief A configuration error, ready to print: "FILE:LINE: message", or "FILE: message" when
/// no line applies.
struct Error {
  std::string message;
};

/// \brief The first error found in one configuration source.
///
/// Every reader of one document shares one Diagnostics. The first error recorded wins; later
/// ones are dropped, and readers do no more work once one is recorded, so a caller reads its
/// whole document and checks error() once at the end.
///
/// Thread safety: none; one thread per instance.
class Diagnostics {
 public:
  /// \param[in] source the file name errors start with
  explicit Diagnostics(std::string source);

  /// \brief Records "SOURCE:LINE: message" unless an error is recorded already.
  void fail(int line, const std::string& message);
  /// \brief Records "SOURCE: message" (no line applies) unless an error is recorded already.
  void failWithoutLine(const std::string& message);

  /// \return true while no error is recorded
  [[nodiscard]] bool ok() const { return !error_.has_value(); }
  /// \return the first error, or std::nullopt
  [[nodiscard]] const std::optional<Error>& error() const { return error_; }
  [[nodiscard]] const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::optional<Error> error_;
};

}  // namespace divsnav::config
