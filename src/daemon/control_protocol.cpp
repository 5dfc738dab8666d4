#include "divsnav/daemon/control_protocol.h"

#include <array>
#include <cmath>
#include <exception>
#include <initializer_list>
#include <limits>
#include <utility>

#include "divsnav/daemon/daemon_paths.h"

namespace divsnav::daemon {

namespace {

using nlohmann::json;

constexpr std::size_t kMaxMessageBytes = 1024;

struct CommandSpelling {
  Command command;
  std::string_view name;
};

constexpr std::array<CommandSpelling, 15> kCommandNames{{
    {Command::kStatus, "status"},
    {Command::kTeachStart, "teach.start"},
    {Command::kTeachStop, "teach.stop"},
    {Command::kReplayStart, "replay.start"},
    {Command::kReplayStop, "replay.stop"},
    {Command::kPause, "pause"},
    {Command::kResume, "resume"},
    {Command::kRecover, "recover"},
    {Command::kRoutesList, "routes.list"},
    {Command::kRoutesShow, "routes.show"},
    {Command::kRoutesDelete, "routes.delete"},
    {Command::kDumpLog, "dump-log"},
    {Command::kSimButton, "sim.button"},
    {Command::kSimFault, "sim.fault"},
    {Command::kSimPlace, "sim.place"},
}};

struct ErrorSpelling {
  ErrorCode code;
  std::string_view name;
};

constexpr std::array<ErrorSpelling, 6> kErrorNames{{
    {ErrorCode::kBadRequest, "bad_request"},
    {ErrorCode::kTooLarge, "too_large"},
    {ErrorCode::kUnsupportedVersion, "unsupported_version"},
    {ErrorCode::kUnknownCommand, "unknown_command"},
    {ErrorCode::kRefused, "refused"},
    {ErrorCode::kInternal, "internal"},
}};

constexpr std::string_view kFaultKinds[] = {"camera_stale", "odometry_stale", "heartbeat_lost",
                                            "bus_off", "camera_blank"};

ControlError bad(std::string message) {
  return {ErrorCode::kBadRequest, std::move(message)};
}

std::string_view stripLineEnd(std::string_view line) {
  if (!line.empty() && line.back() == '\n') {
    line.remove_suffix(1);
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
  }
  return line;
}

// A JSON integer that fits std::int64_t (7.0 and 1e3 are numbers but not integers).
std::optional<std::int64_t> asInt64(const json& value) {
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      return std::nullopt;
    }
    return static_cast<std::int64_t>(u);
  }
  if (value.is_number_integer()) {
    return value.get<std::int64_t>();
  }
  return std::nullopt;
}

// One argument of a command: its key, whether it must be given, and how to check its value
// (an error message, or empty when the value is good).
struct ArgSpec {
  std::string_view key;
  bool required;
  std::optional<std::string> (*check)(const json& value);
};

std::optional<std::string> routeName(const json& value) {
  if (!value.is_string()) {
    return "must be a string";
  }
  if (auto error = routeNameError(value.get_ref<const std::string&>())) {
    return "is invalid: " + *error;
  }
  return std::nullopt;
}

std::optional<std::string> routeOrLatest(const json& value) {
  if (value.is_string() && value.get_ref<const std::string&>() == "latest") {
    return std::nullopt;
  }
  return routeName(value);
}

std::optional<std::string> boolean(const json& value) {
  if (value.is_boolean()) {
    return std::nullopt;
  }
  return "must be true or false";
}

std::optional<std::string> absolutePath(const json& value) {
  if (!value.is_string()) {
    return "must be a string";
  }
  const auto& s = value.get_ref<const std::string&>();
  if (s.empty() || s.front() != '/') {
    return "must be an absolute path";
  }
  if (s.find('\0') != std::string::npos) {
    return "must not contain a NUL character";
  }
  if (s.size() > 4095) {
    return "is longer than 4095 bytes";
  }
  return std::nullopt;
}

// A finite JSON number (integers count) in [lo, hi]; \a open_lo excludes lo itself.
std::optional<std::string> numberIn(const json& value, double lo, double hi, bool open_lo) {
  if (!value.is_number()) {
    return "must be a number";
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) {
    return "must be a finite number";
  }
  if (x < lo || x > hi || (open_lo && x == lo)) {
    std::string message = "must be in ";
    message += open_lo ? '(' : '[';
    message += json(lo).dump();
    message += ", ";
    message += json(hi).dump();
    message += ']';
    return message;
  }
  return std::nullopt;
}

std::optional<std::string> sinceS(const json& value) {
  if (auto error = numberIn(value, 0.0, std::numeric_limits<double>::max(), false)) {
    return value.is_number() && std::isfinite(value.get<double>()) ? "must not be negative"
                                                                   : *error;
  }
  return std::nullopt;
}

std::optional<std::string> timeoutS(const json& value) {
  return numberIn(value, 0.0, kMaxReplyTimeoutS, true);
}

std::optional<std::string> forS(const json& value) {
  return numberIn(value, 0.0, kMaxSimFaultS, true);
}

std::optional<std::string> headingDeg(const json& value) {
  return numberIn(value, -180.0, 180.0, false);
}

std::optional<std::string> lateralM(const json& value) {
  return numberIn(value, -kMaxSimPlaceLateralM, kMaxSimPlaceLateralM, false);
}

std::optional<std::string> pressKind(const json& value) {
  if (value.is_string()) {
    const auto& s = value.get_ref<const std::string&>();
    if (s == "short" || s == "long") {
      return std::nullopt;
    }
  }
  return R"(must be "short" or "long")";
}

std::optional<std::string> faultKind(const json& value) {
  if (value.is_string()) {
    const auto& s = value.get_ref<const std::string&>();
    for (const auto kind : kFaultKinds) {
      if (s == kind) {
        return std::nullopt;
      }
    }
  }
  return "must be one of camera_stale, odometry_stale, heartbeat_lost, bus_off, camera_blank";
}

std::optional<ControlError> checkArgs(Command cmd, const json& args,
                                      std::initializer_list<ArgSpec> specs) {
  const std::string_view name = commandName(cmd);
  for (const auto& [key, value] : args.items()) {
    bool known = false;
    for (const auto& spec : specs) {
      known = known || spec.key == key;
    }
    if (!known) {
      if (specs.size() == 0) {
        return bad(std::string(name) + " takes no arguments (got \"" + key + "\")");
      }
      return bad(std::string(name) + ": unknown argument \"" + key + "\"");
    }
  }
  for (const auto& spec : specs) {
    const auto it = args.find(spec.key);
    if (it == args.end()) {
      if (spec.required) {
        return bad(std::string(name) + ": missing argument \"" + std::string(spec.key) + "\"");
      }
      continue;
    }
    if (auto error = spec.check(*it)) {
      return bad(std::string(name) + ": \"" + std::string(spec.key) + "\" " + *error);
    }
  }
  return std::nullopt;
}

std::optional<ControlError> validateArgs(Command cmd, const json& args) {
  switch (cmd) {
    case Command::kStatus:
    case Command::kTeachStop:
    case Command::kReplayStop:
    case Command::kPause:
    case Command::kResume:
    case Command::kRecover:
    case Command::kRoutesList:
      return checkArgs(cmd, args, {});
    case Command::kTeachStart:
      return checkArgs(cmd, args, {{"name", false, routeName}});
    case Command::kReplayStart:
      return checkArgs(cmd, args,
                       {{"route", false, routeOrLatest},
                        {"force", false, boolean},
                        {"timeout_s", false, timeoutS}});
    case Command::kRoutesShow:
    case Command::kRoutesDelete:
      return checkArgs(cmd, args, {{"name", true, routeName}});
    case Command::kDumpLog:
      return checkArgs(cmd, args, {{"out", true, absolutePath}, {"since_s", false, sinceS}});
    case Command::kSimButton:
      return checkArgs(cmd, args, {{"press", true, pressKind}});
    case Command::kSimFault:
      return checkArgs(cmd, args, {{"kind", true, faultKind}, {"for_s", true, forS}});
    case Command::kSimPlace:
      return checkArgs(cmd, args,
                       {{"heading_deg", true, headingDeg}, {"lateral_m", true, lateralM}});
  }
  return ControlError{ErrorCode::kInternal, "command without argument rules"};
}

// One line, at most kMaxMessageBytes, never cut inside a UTF-8 sequence.
std::string oneLine(std::string_view message) {
  std::string out;
  out.reserve(std::min(message.size(), kMaxMessageBytes));
  for (const char c : message) {
    out.push_back(c == '\n' || c == '\r' ? ' ' : c);
  }
  if (out.size() > kMaxMessageBytes) {
    std::size_t end = kMaxMessageBytes;
    while (end > 0 && (static_cast<unsigned char>(out[end]) & 0xC0) == 0x80) {
      --end;
    }
    out.resize(end);
  }
  return out;
}

std::string serialize(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace) + '\n';
}

json idJson(std::optional<std::int64_t> id) {
  return id ? json(*id) : json(nullptr);
}

// nlohmann's parse messages start with "[json.exception.parse_error.101] "; keep the rest.
std::string parseMessage(const std::exception& e) {
  std::string_view what = e.what();
  if (!what.empty() && what.front() == '[') {
    const auto close = what.find("] ");
    if (close != std::string_view::npos) {
      what.remove_prefix(close + 2);
    }
  }
  return "not JSON: " + std::string(what);
}

}  // namespace

std::string_view errorCodeName(ErrorCode code) {
  for (const auto& e : kErrorNames) {
    if (e.code == code) {
      return e.name;
    }
  }
  return "internal";
}

std::optional<ErrorCode> errorCodeFromName(std::string_view name) {
  for (const auto& e : kErrorNames) {
    if (e.name == name) {
      return e.code;
    }
  }
  return std::nullopt;
}

ControlError refused(std::string message) {
  return {ErrorCode::kRefused, std::move(message)};
}

std::string_view commandName(Command command) {
  for (const auto& c : kCommandNames) {
    if (c.command == command) {
      return c.name;
    }
  }
  return "?";
}

std::optional<Command> commandFromName(std::string_view name) {
  for (const auto& c : kCommandNames) {
    if (c.name == name) {
      return c.command;
    }
  }
  return std::nullopt;
}

bool isReadCommand(Command command) {
  return command == Command::kStatus || command == Command::kRoutesList ||
         command == Command::kRoutesShow;
}

std::variant<ControlRequest, ControlError> parseRequest(std::string_view line,
                                                        std::optional<std::int64_t>* id) {
  if (id != nullptr) {
    *id = std::nullopt;
  }
  line = stripLineEnd(line);
  if (line.size() > kMaxRequestBytes) {
    return ControlError{ErrorCode::kTooLarge,
                        "request longer than " + std::to_string(kMaxRequestBytes) + " bytes"};
  }
  try {
    const json doc = json::parse(line.begin(), line.end());
    if (!doc.is_object()) {
      return bad("a request is a JSON object");
    }
    const auto v = doc.find("v");
    if (v == doc.end()) {
      return bad("missing \"v\" (the protocol version, 1)");
    }
    const auto version = asInt64(*v);
    if (!version) {
      return bad("\"v\" must be an integer");
    }
    // The id is read before the version is judged, so that even that refusal carries it.
    const auto id_it = doc.find("id");
    const auto request_id = id_it == doc.end() ? std::nullopt : asInt64(*id_it);
    if (id != nullptr) {
      *id = request_id;
    }
    if (*version != kProtocolVersion) {
      return ControlError{ErrorCode::kUnsupportedVersion,
                          "protocol version " + std::to_string(*version) +
                              " is not supported (this daemon speaks version " +
                              std::to_string(kProtocolVersion) + ")"};
    }
    if (id_it == doc.end()) {
      return bad("missing \"id\" (an integer)");
    }
    if (!request_id) {
      return bad("\"id\" must be an integer");
    }
    for (const auto& [key, value] : doc.items()) {
      if (key != "v" && key != "id" && key != "cmd" && key != "args") {
        return bad("unknown field \"" + key + "\"");
      }
    }
    const auto cmd_it = doc.find("cmd");
    if (cmd_it == doc.end()) {
      return bad("missing \"cmd\"");
    }
    if (!cmd_it->is_string()) {
      return bad("\"cmd\" must be a string");
    }
    const auto& cmd_name = cmd_it->get_ref<const std::string&>();
    const auto cmd = commandFromName(cmd_name);
    if (!cmd) {
      return ControlError{ErrorCode::kUnknownCommand, "unknown command \"" + cmd_name + "\""};
    }
    ControlRequest request;
    request.id = *request_id;
    request.cmd = *cmd;
    const auto args_it = doc.find("args");
    if (args_it != doc.end() && !args_it->is_null()) {
      if (!args_it->is_object()) {
        return bad("\"args\" must be an object");
      }
      request.args = *args_it;
    }
    if (auto error = validateArgs(*cmd, request.args)) {
      return *error;
    }
    return request;
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range (1e999).
    return bad(parseMessage(e));
  } catch (const std::exception& e) {
    return ControlError{ErrorCode::kInternal, std::string("request not read: ") + e.what()};
  }
}

std::string requestLine(std::int64_t id, Command cmd, const nlohmann::json& args) {
  json doc = {{"v", kProtocolVersion}, {"id", id}, {"cmd", std::string(commandName(cmd))}};
  if (!args.is_null()) {
    doc["args"] = args;
  }
  return serialize(doc);
}

std::string okReply(std::int64_t id, const nlohmann::json& result) {
  std::string line;
  try {
    line = serialize({{"v", kProtocolVersion}, {"id", id}, {"ok", true}, {"result", result}});
  } catch (const std::exception& e) {
    return errorReply(id, {ErrorCode::kInternal, std::string("reply not written: ") + e.what()});
  }
  if (line.size() > kMaxReplyBytes) {
    return errorReply(id, {ErrorCode::kInternal,
                           "reply of " + std::to_string(line.size()) + " bytes exceeds the " +
                               std::to_string(kMaxReplyBytes) + "-byte limit"});
  }
  return line;
}

std::string errorReply(std::optional<std::int64_t> id, const ControlError& error) {
  const json doc = {
      {"v", kProtocolVersion},
      {"id", idJson(id)},
      {"ok", false},
      {"error",
       {{"code", std::string(errorCodeName(error.code))}, {"message", oneLine(error.message)}}}};
  return serialize(doc);
}

std::string replyLine(std::optional<std::int64_t> id, const ControlReply& reply) {
  if (const auto* error = std::get_if<ControlError>(&reply)) {
    return errorReply(id, *error);
  }
  if (!id) {
    return errorReply(id, {ErrorCode::kInternal, "a result needs the request's id"});
  }
  return okReply(*id, std::get<json>(reply));
}

std::variant<ParsedReply, std::string> parseReply(std::string_view line) {
  line = stripLineEnd(line);
  if (line.size() > kMaxReplyBytes) {
    return std::string("reply longer than ") + std::to_string(kMaxReplyBytes) + " bytes";
  }
  try {
    json doc = json::parse(line.begin(), line.end());
    if (!doc.is_object()) {
      return std::string("reply is not a JSON object");
    }
    const auto v = doc.find("v");
    if (v == doc.end() || asInt64(*v) != std::optional<std::int64_t>(kProtocolVersion)) {
      return std::string("reply is not protocol version 1");
    }
    ParsedReply parsed;
    const auto id = doc.find("id");
    if (id == doc.end() || (!id->is_null() && !asInt64(*id))) {
      return std::string("reply has no valid \"id\"");
    }
    parsed.id = id->is_null() ? std::nullopt : asInt64(*id);
    const auto ok = doc.find("ok");
    if (ok == doc.end() || !ok->is_boolean()) {
      return std::string("reply has no boolean \"ok\"");
    }
    if (ok->get<bool>()) {
      const auto result = doc.find("result");
      if (result == doc.end()) {
        return std::string("reply has no \"result\"");
      }
      parsed.reply = std::move(*result);
      return parsed;
    }
    const auto error = doc.find("error");
    if (error == doc.end() || !error->is_object()) {
      return std::string("reply has no \"error\" object");
    }
    const auto code = error->find("code");
    const auto message = error->find("message");
    if (code == error->end() || !code->is_string() || message == error->end() ||
        !message->is_string()) {
      return std::string(R"(reply's "error" lacks a string "code" or "message")");
    }
    // A code from a newer daemon is still an error the user must see.
    const auto known = errorCodeFromName(code->get_ref<const std::string&>());
    parsed.reply = ControlError{known.value_or(ErrorCode::kInternal), message->get<std::string>()};
    return parsed;
  } catch (const std::exception& e) {
    return "reply " + parseMessage(e);
  }
}

}  // namespace divsnav::daemon
