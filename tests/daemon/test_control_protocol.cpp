#include <gtest/gtest.h>

#include <set>
#include <string>

#include "divsnav/daemon/control_protocol.h"

namespace divsnav::daemon {
namespace {

using nlohmann::json;

ControlRequest parsedOk(const std::string& line) {
  auto parsed = parseRequest(line);
  if (auto* error = std::get_if<ControlError>(&parsed)) {
    ADD_FAILURE() << line << " -> " << errorCodeName(error->code) << ": " << error->message;
    return {};
  }
  return std::get<ControlRequest>(parsed);
}

ErrorCode errorOf(const std::string& line, std::string* message = nullptr) {
  auto parsed = parseRequest(line);
  if (std::holds_alternative<ControlRequest>(parsed)) {
    ADD_FAILURE() << line << " was accepted";
    return ErrorCode::kInternal;
  }
  const auto& error = std::get<ControlError>(parsed);
  EXPECT_FALSE(error.message.empty()) << line;
  EXPECT_EQ(error.message.find('\n'), std::string::npos) << line;
  if (message != nullptr) {
    *message = error.message;
  }
  return error.code;
}

std::string request(const std::string& cmd, const std::string& args = "") {
  std::string line = R"({"v":1,"id":7,"cmd":")" + cmd + '"';
  if (!args.empty()) {
    line += R"(,"args":)" + args;
  }
  return line + "}";
}

TEST(ControlProtocol, NamesRoundTripAndAreDistinct) {
  std::set<std::string_view> names;
  for (const Command c : kAllCommands) {
    const auto name = commandName(c);
    EXPECT_EQ(commandFromName(name), c);
    EXPECT_TRUE(names.insert(name).second) << name;
  }
  EXPECT_EQ(names.size(), 15U);
  EXPECT_FALSE(commandFromName("Status"));
  EXPECT_FALSE(commandFromName("routes"));
  for (const auto* code : {"bad_request", "too_large", "unsupported_version", "unknown_command",
                           "refused", "internal"}) {
    const auto parsed = errorCodeFromName(code);
    ASSERT_TRUE(parsed) << code;
    EXPECT_EQ(errorCodeName(*parsed), code);
  }
  EXPECT_FALSE(errorCodeFromName("REFUSED"));
}

TEST(ControlProtocol, EveryCommandsValidForms) {
  const std::pair<std::string, std::string> valid[] = {
      {"status", ""},
      {"status", "{}"},
      {"status", "null"},
      {"teach.start", ""},
      {"teach.start", R"({"name":"hall_2-B"})"},
      {"teach.stop", ""},
      {"replay.start", ""},
      {"replay.start", R"({"route":"latest"})"},
      {"replay.start", R"({"route":"hall"})"},
      {"replay.start", R"({"route":"hall","force":true,"timeout_s":5})"},
      {"replay.start", R"({"timeout_s":0.25})"},
      {"replay.start", R"({"timeout_s":3600})"},
      {"replay.stop", ""},
      {"pause", ""},
      {"resume", ""},
      {"recover", ""},
      {"routes.list", ""},
      {"routes.show", R"({"name":"hall"})"},
      {"routes.delete", R"({"name":"hall"})"},
      {"dump-log", R"({"out":"/tmp/x.mcap"})"},
      {"dump-log", R"({"out":"/tmp/x.mcap","since_s":30})"},
      {"dump-log", R"({"out":"/tmp/x.mcap","since_s":0.5})"},
      {"sim.button", R"({"press":"short"})"},
      {"sim.button", R"({"press":"long"})"},
      {"sim.fault", R"({"kind":"camera_stale","for_s":2})"},
      {"sim.fault", R"({"kind":"odometry_stale","for_s":0.25})"},
      {"sim.fault", R"({"kind":"heartbeat_lost","for_s":1})"},
      {"sim.fault", R"({"kind":"bus_off","for_s":1})"},
      {"sim.fault", R"({"kind":"camera_blank","for_s":86400})"},
      {"sim.place", R"({"heading_deg":5,"lateral_m":-0.2})"},
      {"sim.place", R"({"heading_deg":-180.0,"lateral_m":100})"},
  };
  std::set<std::string> seen;
  for (const auto& [cmd, args] : valid) {
    const ControlRequest r = parsedOk(request(cmd, args));
    EXPECT_EQ(r.version, 1);
    EXPECT_EQ(r.id, 7);
    EXPECT_EQ(commandName(r.cmd), cmd);
    EXPECT_TRUE(r.args.is_object());
    seen.insert(cmd);
  }
  EXPECT_EQ(seen.size(), 15U) << "every command has a valid form above";
  // The arguments reach the handler as sent; absent optional ones stay absent.
  const auto dump = parsedOk(request("dump-log", R"({"out":"/tmp/x.mcap","since_s":30})"));
  EXPECT_EQ(dump.args.at("out"), "/tmp/x.mcap");
  EXPECT_EQ(dump.args.at("since_s"), 30);
  EXPECT_FALSE(parsedOk(request("replay.start")).args.contains("route"));
}

TEST(ControlProtocol, LineEndsWhitespaceAndIdRange) {
  EXPECT_EQ(parsedOk(request("status") + "\n").cmd, Command::kStatus);
  EXPECT_EQ(parsedOk(request("status") + "\r\n").cmd, Command::kStatus);
  EXPECT_EQ(parsedOk(R"(  { "cmd" : "pause", "id" : 1, "v" : 1 }  )").cmd, Command::kPause);
  EXPECT_EQ(parsedOk(R"({"v":1,"id":-9223372036854775808,"cmd":"status"})").id, INT64_MIN);
  EXPECT_EQ(parsedOk(R"({"v":1,"id":9223372036854775807,"cmd":"status"})").id, INT64_MAX);
  EXPECT_EQ(errorOf(R"({"v":1,"id":9223372036854775808,"cmd":"status"})"), ErrorCode::kBadRequest);
}

TEST(ControlProtocol, MalformedRequestsGetTheRightCode) {
  const std::pair<std::string, ErrorCode> cases[] = {
      {"", ErrorCode::kBadRequest},
      {"status", ErrorCode::kBadRequest},
      {"{", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7,"cmd":"status"} {})", ErrorCode::kBadRequest},
      {"[1,2]", ErrorCode::kBadRequest},
      {"\"status\"", ErrorCode::kBadRequest},
      {"42", ErrorCode::kBadRequest},
      {"null", ErrorCode::kBadRequest},
      {R"({"id":7,"cmd":"status"})", ErrorCode::kBadRequest},
      {R"({"v":"1","id":7,"cmd":"status"})", ErrorCode::kBadRequest},
      {R"({"v":1.5,"id":7,"cmd":"status"})", ErrorCode::kBadRequest},
      {R"({"v":2,"id":7,"cmd":"status"})", ErrorCode::kUnsupportedVersion},
      {R"({"v":0,"id":7,"cmd":"anything","args":[]})", ErrorCode::kUnsupportedVersion},
      {R"({"v":1,"cmd":"status"})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":"7","cmd":"status"})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7.5,"cmd":"status"})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":1e400,"cmd":"status"})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7,"cmd":3})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7,"cmd":null})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7,"cmd":"status","extra":1})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7,"cmd":"reboot"})", ErrorCode::kUnknownCommand},
      {R"({"v":1,"id":7,"cmd":"routes"})", ErrorCode::kUnknownCommand},
      {R"({"v":1,"id":7,"cmd":""})", ErrorCode::kUnknownCommand},
      {R"({"v":1,"id":7,"cmd":"status","args":[]})", ErrorCode::kBadRequest},
      {R"({"v":1,"id":7,"cmd":"status","args":"x"})", ErrorCode::kBadRequest},
      {"{\"v\":1,\"id\":7,\"cmd\":\"st\xff\"}", ErrorCode::kBadRequest},  // not UTF-8
      {"{\"v\":1,\"id\":7,\"cmd\":\"status\"}\n{}", ErrorCode::kBadRequest},
      {request("sim.place", R"({"heading_deg":NaN,"lateral_m":0})"), ErrorCode::kBadRequest},
      {request("sim.place", R"({"heading_deg":-1e999,"lateral_m":0})"), ErrorCode::kBadRequest},
      {request("sim.fault", R"({"kind":"bus_off","for_s":1e999})"), ErrorCode::kBadRequest},
      {request("dump-log", R"({"out":"/x.mcap","since_s":1e400})"), ErrorCode::kBadRequest},
      {request("sim.place", R"({"heading_deg":Infinity,"lateral_m":0})"), ErrorCode::kBadRequest},
  };
  for (const auto& [line, code] : cases) {
    EXPECT_EQ(errorOf(line), code) << line;
  }
}

TEST(ControlProtocol, MalformedArgumentsAreBadRequests) {
  const std::pair<std::string, std::string> cases[] = {
      {"status", R"({"verbose":true})"},
      {"pause", R"({"x":1})"},
      {"teach.start", R"({"name":3})"},
      {"teach.start", R"({"name":""})"},
      {"teach.start", R"({"name":"../etc"})"},
      {"teach.start", R"({"name":"a.b"})"},
      {"teach.start", R"({"name":"latest"})"},
      {"teach.start", R"({"route":"hall"})"},
      {"replay.start", R"({"route":null})"},
      {"replay.start", R"({"route":"x/y"})"},
      {"replay.start", R"({"name":"hall"})"},
      {"replay.start", R"({"timeout_s":0})"},
      {"replay.start", R"({"timeout_s":-1})"},
      {"replay.start", R"({"timeout_s":3601})"},
      {"replay.start", R"({"timeout_s":"5"})"},
      {"routes.show", ""},
      {"routes.show", R"({"name":["hall"]})"},
      {"routes.show", R"({"name":"latest"})"},
      {"routes.delete", R"({})"},
      {"routes.delete", R"({"name":"/abs"})"},
      {"routes.delete",
       R"({"name":"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"})"},
      {"dump-log", ""},
      {"dump-log", R"({"out":"relative.mcap"})"},
      {"dump-log", R"({"out":""})"},
      {"dump-log", R"({"out":1})"},
      {"dump-log", R"({"out":"/x\u0000y"})"},
      {"dump-log", R"({"out":"/x.mcap","since_s":-1})"},
      {"dump-log", R"({"out":"/x.mcap","since_s":"5"})"},
      {"sim.button", ""},
      {"sim.button", R"({"press":"medium"})"},
      {"sim.button", R"({"press":"Short"})"},
      {"sim.button", R"({"press":true})"},
      {"sim.fault", R"({"kind":"low_confidence","for_s":1})"},
      {"sim.fault", R"({"kind":"camera_stale"})"},
      {"sim.fault", R"({"for_s":1})"},
      {"sim.fault", R"({"kind":"camera_stale","for_s":0})"},
      {"sim.fault", R"({"kind":"camera_stale","for_s":-2})"},
      {"sim.fault", R"({"kind":"camera_stale","for_s":86401})"},
      {"sim.fault", R"({"kind":"camera_stale","for_s":"1"})"},
      {"sim.place", R"({"heading_deg":5})"},
      {"sim.place", R"({"lateral_m":0.1})"},
      {"sim.place", R"({"heading_deg":181,"lateral_m":0})"},
      {"sim.place", R"({"heading_deg":0,"lateral_m":100.5})"},
      {"sim.place", R"({"heading_deg":1e308,"lateral_m":0})"},
      {"sim.place", R"({"heading_deg":null,"lateral_m":0})"},
  };
  for (const auto& [cmd, args] : cases) {
    std::string message;
    EXPECT_EQ(errorOf(request(cmd, args), &message), ErrorCode::kBadRequest) << cmd << " " << args;
    EXPECT_NE(message.find(cmd), std::string::npos) << "names the command: " << message;
  }
}

TEST(ControlProtocol, OversizedLinesAreTooLarge) {
  const std::string body = R"("v":1,"id":7,"cmd":"status","args":{}})";
  auto padded = [&](std::size_t size) {
    std::string line = "{";
    line.append(size - 1 - body.size(), ' ');
    line += body;
    return line;
  };
  ASSERT_EQ(padded(kMaxRequestBytes).size(), kMaxRequestBytes);
  EXPECT_EQ(parsedOk(padded(kMaxRequestBytes) + "\n").cmd, Command::kStatus);
  EXPECT_EQ(errorOf(padded(kMaxRequestBytes + 1)), ErrorCode::kTooLarge);
  EXPECT_EQ(errorOf(std::string(100000, 'x')), ErrorCode::kTooLarge);
}

TEST(ControlProtocol, TheIdIsReportedEvenForRefusedRequests) {
  std::optional<std::int64_t> id;
  (void)parseRequest(R"({"v":1,"id":42,"cmd":"nope"})", &id);
  EXPECT_EQ(id, 42);
  (void)parseRequest(R"({"v":2,"id":43,"cmd":"status"})", &id);
  EXPECT_EQ(id, 43);
  (void)parseRequest(R"({"v":1,"id":44,"cmd":"sim.button","args":{"press":1}})", &id);
  EXPECT_EQ(id, 44);
  (void)parseRequest("not json", &id);
  EXPECT_FALSE(id);
  (void)parseRequest(R"({"v":1,"id":"x","cmd":"status"})", &id);
  EXPECT_FALSE(id);
}

TEST(ControlProtocol, RequestLineIsWhatParseRequestReads) {
  const std::string line =
      requestLine(9, Command::kSimPlace, {{"heading_deg", 5.0}, {"lateral_m", 0.25}});
  ASSERT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1);
  const auto r = parsedOk(line);
  EXPECT_EQ(r.id, 9);
  EXPECT_EQ(r.cmd, Command::kSimPlace);
  EXPECT_DOUBLE_EQ(r.args.at("lateral_m").get<double>(), 0.25);
  EXPECT_EQ(json::parse(requestLine(1, Command::kStatus)).count("args"), 0U);
}

TEST(ControlProtocol, RepliesAreOneLineAndReadBack) {
  const std::string ok = okReply(7, {{"mode", "idle"}, {"route", nullptr}});
  ASSERT_EQ(ok.find('\n'), ok.size() - 1);
  const json doc = json::parse(ok);
  EXPECT_EQ(doc.at("v"), 1);
  EXPECT_EQ(doc.at("id"), 7);
  EXPECT_EQ(doc.at("ok"), true);
  EXPECT_EQ(doc.at("result").at("mode"), "idle");
  auto parsed = parseReply(ok);
  ASSERT_TRUE(std::holds_alternative<ParsedReply>(parsed));
  const auto& reply = std::get<ParsedReply>(parsed);
  EXPECT_EQ(reply.id, 7);
  ASSERT_TRUE(std::holds_alternative<json>(reply.reply));
  EXPECT_EQ(std::get<json>(reply.reply).at("mode"), "idle");

  const std::string err = errorReply(std::nullopt, refused("no route named x\nsecond line"));
  ASSERT_EQ(err.find('\n'), err.size() - 1);
  const json edoc = json::parse(err);
  EXPECT_TRUE(edoc.at("id").is_null());
  EXPECT_EQ(edoc.at("ok"), false);
  EXPECT_EQ(edoc.at("error").at("code"), "refused");
  EXPECT_EQ(edoc.at("error").at("message"), "no route named x second line");
  auto eparsed = parseReply(err);
  ASSERT_TRUE(std::holds_alternative<ParsedReply>(eparsed));
  const auto& ereply = std::get<ParsedReply>(eparsed);
  EXPECT_FALSE(ereply.id);
  ASSERT_TRUE(std::holds_alternative<ControlError>(ereply.reply));
  EXPECT_EQ(std::get<ControlError>(ereply.reply).code, ErrorCode::kRefused);
}

TEST(ControlProtocol, RepliesSurviveBadUtf8AndOversizedResults) {
  const std::string ok = okReply(1, {{"reason", std::string("bad \xff byte")}});
  EXPECT_TRUE(json::accept(ok));
  const std::string big = okReply(2, {{"blob", std::string(kMaxReplyBytes, 'a')}});
  EXPECT_LE(big.size(), kMaxReplyBytes);
  const json doc = json::parse(big);
  EXPECT_EQ(doc.at("id"), 2);
  EXPECT_EQ(doc.at("error").at("code"), "internal");
  const std::string long_message = errorReply(3, refused(std::string(5000, 'm')));
  EXPECT_LT(long_message.size(), 2000U);
}

TEST(ControlProtocol, MalformedRepliesAreNamed) {
  for (const char* line : {"", "x", "[]", R"({"v":2,"id":1,"ok":true,"result":{}})",
                           R"({"v":1,"ok":true,"result":{}})", R"({"v":1,"id":1,"result":{}})",
                           R"({"v":1,"id":1,"ok":true})", R"({"v":1,"id":1,"ok":false})",
                           R"({"v":1,"id":1,"ok":false,"error":{"code":"refused"}})"}) {
    auto parsed = parseReply(line);
    ASSERT_TRUE(std::holds_alternative<std::string>(parsed)) << line;
    EXPECT_FALSE(std::get<std::string>(parsed).empty());
  }
  // An error code from a newer daemon is still an error.
  auto parsed = parseReply(R"({"v":1,"id":1,"ok":false,"error":{"code":"busy","message":"m"}})");
  ASSERT_TRUE(std::holds_alternative<ParsedReply>(parsed));
  EXPECT_EQ(std::get<ControlError>(std::get<ParsedReply>(parsed).reply).code, ErrorCode::kInternal);
}

}  // namespace
}  // namespace divsnav::daemon
