// Fuzz target: the control-socket request parser (and, on the same bytes, the reply parser
// divsctl uses). Any input must either parse into a request that satisfies the protocol's
// promises or be refused with one line and a code that survives the reply round trip.

#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "divsnav/daemon/control_protocol.h"

namespace {

namespace daemon = divsnav::daemon;

void check(bool condition) {
  if (!condition) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::optional<std::int64_t> id;
  const auto parsed = daemon::parseRequest(text, &id);
  if (const auto* request = std::get_if<daemon::ControlRequest>(&parsed)) {
    check(request->version == daemon::kProtocolVersion);
    check(request->args.is_object());
    check(id == request->id);
    check(daemon::commandFromName(daemon::commandName(request->cmd)) == request->cmd);
    // What divsctl would send for it parses back to the same request.
    const auto again =
        daemon::parseRequest(daemon::requestLine(request->id, request->cmd, request->args));
    const auto* same = std::get_if<daemon::ControlRequest>(&again);
    check(same != nullptr && same->id == request->id && same->cmd == request->cmd &&
          same->args == request->args);
    const auto reply = daemon::parseReply(daemon::okReply(request->id, request->args));
    check(std::holds_alternative<daemon::ParsedReply>(reply));
  } else {
    const auto& error = std::get<daemon::ControlError>(parsed);
    check(!error.message.empty() && error.message.find('\n') == std::string::npos);
    check(error.code != daemon::ErrorCode::kRefused);  // only handlers refuse
    // Too large exactly when over the limit (a "\r\n" line end does not count).
    if (error.code == daemon::ErrorCode::kTooLarge) {
      check(size > daemon::kMaxRequestBytes);
    }
    if (size > daemon::kMaxRequestBytes + 2) {
      check(error.code == daemon::ErrorCode::kTooLarge);
    }
    const std::string line = daemon::errorReply(id, error);
    check(!line.empty() && line.back() == '\n' && line.find('\n') == line.size() - 1);
    const auto reply = daemon::parseReply(line);
    const auto* back = std::get_if<daemon::ParsedReply>(&reply);
    check(back != nullptr && back->id == id);
    const auto* back_error = std::get_if<daemon::ControlError>(&back->reply);
    check(back_error != nullptr && back_error->code == error.code);
  }
  // The reply parser on arbitrary bytes: a reply or one line saying why not.
  const auto as_reply = daemon::parseReply(text);
  if (const auto* why = std::get_if<std::string>(&as_reply)) {
    check(!why->empty());
  }
  return 0;
}
