// Fuzz target: divsd's configuration parser. Any input must either parse into a configuration
// that validate() accepts and that --print-config reproduces exactly, or be refused with one
// line naming the file.

#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "divsnav/daemon/daemon_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace divsnav;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  config::Diagnostics diagnostics("fuzz.toml");
  const auto parsed = daemon::parseDaemonConfig(text, diagnostics);
  if (parsed.has_value() != diagnostics.ok()) {
    std::abort();  // a result and an error, or neither
  }
  if (parsed) {
    if (daemon::validate(*parsed)) {
      std::abort();  // the parser returned a configuration its own rules refuse
    }
    // --print-config of what was read is accepted by --check-config and means the same
    const std::string printed = daemon::printDaemonConfig(*parsed);
    config::Diagnostics again("printed.toml");
    const auto back = daemon::parseDaemonConfig(printed, again);
    if (!back || !(*back == *parsed) || daemon::printDaemonConfig(*back) != printed) {
      std::abort();
    }
    return 0;
  }
  const std::string& error = diagnostics.error()->message;
  if (error.find('\n') != std::string::npos || error.rfind("fuzz.toml:", 0) != 0) {
    std::abort();  // a refusal is one line that names the file
  }
  return 0;
}
