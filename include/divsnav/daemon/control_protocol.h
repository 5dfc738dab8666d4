#pragma once

// The control-socket protocol between divsd and divsctl (DESIGN.md §4 "divsd and divsctl"):
// one JSON object per line ('\n'-terminated, UTF-8), versioned, size-limited.
//
//   request  {"v":1,"id":7,"cmd":"status","args":{...}}            ("args" may be left out)
//   reply    {"v":1,"id":7,"ok":true,"result":{...}}
//            {"v":1,"id":7,"ok":false,"error":{"code":"refused","message":"no route named x"}}
//
// A reply carries the request's id; "id" is null when the request's id could not be read. This
// header is the single declaration of the command names, their arguments and the error codes;
// divsd's handler and divsctl both use it. Pure: no I/O, no threads; not real-time safe (it
// allocates), every function may be called from any thread.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace divsnav::daemon {

/// \brief The protocol version this build speaks ("v" of every request and reply).
inline constexpr int kProtocolVersion = 1;
/// \brief Longest request line accepted, in bytes, without its '\n'.
inline constexpr std::size_t kMaxRequestBytes = 4096;
/// \brief Longest reply line sent, in bytes, with its '\n'. A result that would not fit is
/// replaced by an `internal` error.
inline constexpr std::size_t kMaxReplyBytes = std::size_t{1024} * 1024;

/// \brief Why a request did not succeed; the wire spelling is errorCodeName().
enum class ErrorCode {
  kBadRequest,          ///< "bad_request": not JSON, not an object, missing or wrongly typed field
  kTooLarge,            ///< "too_large": the line is longer than kMaxRequestBytes
  kUnsupportedVersion,  ///< "unsupported_version": "v" is not kProtocolVersion
  kUnknownCommand,      ///< "unknown_command": "cmd" names no command
  kRefused,             ///< "refused": understood, but the daemon will not (divsctl exits 2)
  kInternal,            ///< "internal": the daemon failed to answer (a bug, or a reply too large)
};

/// \brief The wire spelling of \a code ("bad_request", ...).
[[nodiscard]] std::string_view errorCodeName(ErrorCode code);
/// \brief The code spelled \a name, or std::nullopt.
[[nodiscard]] std::optional<ErrorCode> errorCodeFromName(std::string_view name);

/// \brief An error reply's content: a code and one line for a human (no '\n').
struct ControlError {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;
};

/// \brief ControlError{ErrorCode::kRefused, message}: what a handler returns when it will not.
[[nodiscard]] ControlError refused(std::string message);

/// \brief The commands; the wire spelling ("cmd") is commandName(). Arguments ("args" keys),
/// checked by parseRequest() — `?` marks an optional key, absent keys stay absent:
/// - kStatus "status", kTeachStop "teach.stop", kReplayStop "replay.stop", kPause "pause",
///   kResume "resume", kRecover "recover", kRoutesList "routes.list": no arguments.
/// - kTeachStart "teach.start": `name?` (string, a route name: routeNameError()).
/// - kReplayStart "replay.start": `route?` (string: a route name or "latest"), `force?` (bool:
///   start even where the start check refuses; logged), `timeout_s?` (number, 0 < x <=
///   kMaxReplyTimeoutS: how long the client waits for the reply; a start that could not be
///   answered within it is refused, so that no replay begins after its client gave up).
/// - kRoutesShow "routes.show", kRoutesDelete "routes.delete": `name` (string, a route name).
/// - kDumpLog "dump-log": `out` (string, an absolute path, the .mcap file to write),
///   `since_s?` (number >= 0: only the last since_s seconds).
/// - kSimButton "sim.button": `press` ("short" | "long").
/// - kSimFault "sim.fault": `kind` ("camera_stale" | "odometry_stale" | "heartbeat_lost" |
///   "bus_off" | "camera_blank"), `for_s` (number, 0 < for_s <= kMaxSimFaultS).
/// - kSimPlace "sim.place": `heading_deg` (number, |x| <= 180), `lateral_m` (number,
///   |y| <= kMaxSimPlaceLateralM), relative to the route start, + = left.
/// Every number must be finite; unknown keys are refused (a misspelt option never goes unseen).
enum class Command {
  kStatus,
  kTeachStart,
  kTeachStop,
  kReplayStart,
  kReplayStop,
  kPause,
  kResume,
  kRecover,
  kRoutesList,
  kRoutesShow,
  kRoutesDelete,
  kDumpLog,
  kSimButton,
  kSimFault,
  kSimPlace,
};

/// \brief Every command, in declaration order (for tests and help texts).
inline constexpr Command kAllCommands[] = {
    Command::kStatus,     Command::kTeachStart, Command::kTeachStop,    Command::kReplayStart,
    Command::kReplayStop, Command::kPause,      Command::kResume,       Command::kRecover,
    Command::kRoutesList, Command::kRoutesShow, Command::kRoutesDelete, Command::kDumpLog,
    Command::kSimButton,  Command::kSimFault,   Command::kSimPlace,
};

/// \brief Longest client wait `replay.start`'s `timeout_s` accepts, in seconds (an hour).
inline constexpr double kMaxReplyTimeoutS = 3600.0;
/// \brief Longest simulated fault `sim.fault` accepts, in seconds (one day).
inline constexpr double kMaxSimFaultS = 86400.0;
/// \brief Largest lateral offset `sim.place` accepts, in metres.
inline constexpr double kMaxSimPlaceLateralM = 100.0;

/// \brief The wire spelling of \a command ("status", "teach.start", ...).
[[nodiscard]] std::string_view commandName(Command command);
/// \brief The command spelled \a name, or std::nullopt.
[[nodiscard]] std::optional<Command> commandFromName(std::string_view name);
/// \brief True for the commands that only read (status, routes.list, routes.show).
[[nodiscard]] bool isReadCommand(Command command);

/// \brief A request that passed parseRequest(): its arguments are valid for its command.
struct ControlRequest {
  int version = kProtocolVersion;  ///< always kProtocolVersion
  std::int64_t id = 0;             ///< echoed in the reply
  Command cmd = Command::kStatus;
  nlohmann::json args = nlohmann::json::object();  ///< always an object, checked per command
};

/// \brief Parses and validates one request line (an optional trailing "\n" or "\r\n" is
/// ignored). Never throws.
/// \param[in] line the request, at most kMaxRequestBytes without its line end
/// \param[out] id when not null, receives the request's id whenever it could be read (also
///   for a refused request, so that the error reply carries it), else std::nullopt
/// \return the request, or the error to reply with: kTooLarge, kBadRequest,
///   kUnsupportedVersion (checked right after the object itself), kUnknownCommand
[[nodiscard]] std::variant<ControlRequest, ControlError> parseRequest(
    std::string_view line, std::optional<std::int64_t>* id = nullptr);

/// \brief The request line (with its '\n') for \a cmd with \a args (an object; null means
/// none). Builds what parseRequest() reads; it does not validate \a args.
[[nodiscard]] std::string requestLine(std::int64_t id, Command cmd,
                                      const nlohmann::json& args = nullptr);

/// \brief What a handler answers: the result (any JSON value, usually an object) or an error.
using ControlReply = std::variant<nlohmann::json, ControlError>;

/// \brief The success reply line (with its '\n'). Invalid UTF-8 in \a result's strings is
/// replaced by U+FFFD; a line longer than kMaxReplyBytes becomes an `internal` error reply.
[[nodiscard]] std::string okReply(std::int64_t id, const nlohmann::json& result);
/// \brief The error reply line (with its '\n'); \a id std::nullopt writes "id":null. A
/// message is cut to one line of at most 1024 bytes.
[[nodiscard]] std::string errorReply(std::optional<std::int64_t> id, const ControlError& error);
/// \brief okReply() or errorReply() for \a reply.
[[nodiscard]] std::string replyLine(std::optional<std::int64_t> id, const ControlReply& reply);

/// \brief A reply line as divsctl reads it.
struct ParsedReply {
  std::optional<std::int64_t> id;  ///< std::nullopt for "id":null
  ControlReply reply;
};

/// \brief Parses one reply line (trailing line end ignored). Never throws.
/// \return the reply, or one line saying why \a line is not a valid reply
[[nodiscard]] std::variant<ParsedReply, std::string> parseReply(std::string_view line);

}  // namespace divsnav::daemon
