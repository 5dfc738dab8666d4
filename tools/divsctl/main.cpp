// divsctl — control divsd over its Unix socket (DESIGN.md §4 "divsd and divsctl").
//
//   divsctl [--socket PATH] [--timeout S] CMD ...
//     status [--json]              teach start [NAME]     teach stop
//     replay start [NAME|latest] [--force] [--json]   replay stop   pause   resume   recover
//     routes list [--json]         routes show NAME [--json]      routes delete NAME
//     dump-log --out FILE.mcap [--since S]
//     sim button short|long        sim fault KIND --for SECONDS
//     sim place --heading-deg X --lateral-m Y
//
// The socket: --socket, else $DIVSD_SOCKET, else $RUNTIME_DIRECTORY/divsd.sock, else
// /run/divsd/divsd.sock. --json prints the daemon's result as it sent it (one line).
// Exit status: 0 done; 2 bad usage, or the daemon refused (one line on stderr saying why);
// 3 no daemon answering (cannot connect, or no reply within --timeout, default 5 s);
// 1 the reply was not the protocol's.

// GCC 12 reports a false "potential null pointer dereference" inside libstdc++ as inlined
// into CLI11's detail::split (a known optimiser false positive). Silence it for the standard
// and CLI11 headers only: the region ends before any of this file's code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <string>
#include <vector>
#pragma GCC diagnostic pop
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <system_error>
#include <thread>

#include "divsnav/daemon/control_protocol.h"
#include "divsnav/daemon/daemon_paths.h"
#include "human_output.h"

namespace {

namespace daemon = divsnav::daemon;
using nlohmann::json;

constexpr int kExitOk = 0;
constexpr int kExitBadReply = 1;
constexpr int kExitRefused = 2;
constexpr int kExitNoDaemon = 3;

using Clock = std::chrono::steady_clock;

int fail(int status, const std::string& message) {
  std::cerr << "divsctl: " << message << '\n';
  return status;
}

// The socket path: --socket, $DIVSD_SOCKET, $RUNTIME_DIRECTORY/divsd.sock, /run/divsd.
std::filesystem::path socketPath(const std::string& option) {
  if (!option.empty()) {
    return option;
  }
  const char* env = std::getenv("DIVSD_SOCKET");
  if (env != nullptr && *env != '\0') {
    return env;
  }
  return daemon::resolvePaths({}).socket();
}

int millisecondsLeft(Clock::time_point deadline) {
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return left <= 0 ? 0 : static_cast<int>(std::min<long long>(left, 1 << 30));
}

struct Exchange {
  int status = kExitOk;  // kExitOk: `reply` holds the reply line
  std::string reply;     // without '\n'
  std::string message;   // why not, when status != kExitOk
};

// Sends \a request to the daemon at \a path and reads one reply line before \a deadline.
Exchange exchange(const std::filesystem::path& path, const std::string& request,
                  Clock::time_point deadline, double timeout_s) {
  Exchange result;
  const std::string where = path.string();
  // printf's %g, which std::to_chars with chars_format::general and precision 6 equals.
  std::array<char, 64> seconds_text{};
  const std::to_chars_result written =
      std::to_chars(seconds_text.data(), seconds_text.data() + seconds_text.size(), timeout_s,
                    std::chars_format::general, 6);
  const std::string seconds(seconds_text.data(),
                            written.ec == std::errc{} ? written.ptr : seconds_text.data());
  auto noDaemon = [&](const std::string& why) {
    result.status = kExitNoDaemon;
    result.message = "no daemon answering on " + where + ": " + why;
    return result;
  };
  auto noReply = [&]() {
    result.status = kExitNoDaemon;
    result.message = "no reply from divsd on " + where + " within " + seconds + " s";
    return result;
  };
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (where.empty() || where.size() >= sizeof(address.sun_path)) {
    return noDaemon("the socket path is empty or too long");
  }
  std::memcpy(address.sun_path, where.c_str(), where.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    return noDaemon(std::strerror(errno));
  }
  struct Closer {
    explicit Closer(int to_close) : fd(to_close) {}
    Closer(const Closer&) = delete;
    Closer& operator=(const Closer&) = delete;
    Closer(Closer&&) = delete;
    Closer& operator=(Closer&&) = delete;
    ~Closer() { ::close(fd); }
    int fd;
  } closer{fd};
  // A Unix socket connects at once or fails; EAGAIN means the daemon's backlog is full.
  while (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    if (errno != EAGAIN && errno != EINTR) {
      return noDaemon(std::strerror(errno));
    }
    if (millisecondsLeft(deadline) == 0) {
      return noReply();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n >= 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (errno == EINTR) {
      continue;
    }
    if (errno != EAGAIN) {
      return noDaemon(std::string("sending failed: ") + std::strerror(errno));
    }
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, millisecondsLeft(deadline)) == 0) {
      return noReply();
    }
  }
  std::string buffer;
  for (;;) {
    const auto end = buffer.find('\n');
    if (end != std::string::npos) {
      result.reply = buffer.substr(0, end);
      return result;
    }
    if (buffer.size() > daemon::kMaxReplyBytes) {
      result.status = kExitBadReply;
      result.message = "the reply from " + where + " is longer than the protocol allows";
      return result;
    }
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, millisecondsLeft(deadline));
    if (ready < 0 && errno == EINTR) {
      continue;
    }
    if (ready <= 0) {
      return noReply();
    }
    char chunk[65536];
    const ssize_t n = ::recv(fd, chunk, sizeof(chunk), 0);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) {
        continue;
      }
      return noDaemon(std::string("connection lost: ") + std::strerror(errno));
    }
    if (n == 0) {
      return noDaemon("it closed the connection without replying");
    }
    buffer.append(chunk, static_cast<std::size_t>(n));
  }
}

// CLI11's message, or a clearer one when a command or subcommand is missing or unknown.
std::string usageError(CLI::App& app, const CLI::ParseError& e) {
  CLI::App* level = &app;
  std::string path;
  for (;;) {
    const auto parsed = level->get_subcommands();
    if (parsed.empty()) {
      break;
    }
    level = parsed.front();
    path += (path.empty() ? "" : " ") + level->get_name();
  }
  const auto choices = level->get_subcommands({});
  if (choices.empty() || !level->get_subcommands().empty()) {
    return e.what();
  }
  std::string names;
  for (const auto* sub : choices) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  const auto extras = level->remaining();
  if (!extras.empty() && !extras.front().empty() && extras.front().front() != '-') {
    return "unknown command \"" + (path.empty() ? "" : path + " ") + extras.front() +
           "\"; commands: " + names;
  }
  if (path.empty()) {
    return "a command is required: " + names;
  }
  return "\"" + path + "\" needs one of: " + names;
}

// What to do once the reply is in.
enum class Output { kAction, kStatus, kRouteList, kObject };

int run(int argc, char** argv) {
  CLI::App app{"Control divsd, the teach-and-replay navigation daemon, over its Unix socket."};
  app.fallthrough();  // --socket, --timeout also after the command
  app.require_subcommand(1);
  std::string socket_option;
  double timeout_s = 5.0;
  bool json_output = false;
  app.add_option("--socket", socket_option,
                 "control socket (default: $DIVSD_SOCKET, else $RUNTIME_DIRECTORY/divsd.sock, "
                 "else /run/divsd/divsd.sock)");
  app.add_option("--timeout", timeout_s, "seconds to wait for the daemon's reply (default 5)")
      ->check(CLI::Range(0.001, 3600.0));

  std::optional<daemon::Command> command;
  json args = json::object();
  Output output = Output::kAction;
  auto on = [&](CLI::App* sub, daemon::Command c, Output o) {
    sub->callback([&, c, o] {
      command = c;
      output = o;
    });
  };
  auto jsonFlag = [&](CLI::App* sub) {
    sub->add_flag("--json", json_output, "print the daemon's result as JSON (one line)");
  };

  auto* status = app.add_subcommand("status", "mode, route, progress, estimate, faults, loop");
  jsonFlag(status);
  on(status, daemon::Command::kStatus, Output::kStatus);

  std::string teach_name;
  auto* teach = app.add_subcommand("teach", "record a route")->require_subcommand(1);
  auto* teach_start = teach->add_subcommand("start",
                                            "start teaching (NAME: default from the "
                                            "daemon)");
  teach_start->add_option("NAME", teach_name, "route name, [A-Za-z0-9_-]{1,64}");
  on(teach_start, daemon::Command::kTeachStart, Output::kAction);
  on(teach->add_subcommand("stop", "stop teaching, keep the route"), daemon::Command::kTeachStop,
     Output::kAction);

  std::string replay_route;
  auto* replay = app.add_subcommand("replay", "drive a taught route")->require_subcommand(1);
  auto* replay_start = replay->add_subcommand("start", "start replaying (default: latest)");
  replay_start->add_option("ROUTE", replay_route, "route name, or latest");
  jsonFlag(replay_start);
  bool replay_force = false;
  replay_start->add_flag("--force", replay_force,
                         "start even when the robot does not seem to be at the route's start "
                         "(the start check's refusal is logged, not obeyed)");
  on(replay_start, daemon::Command::kReplayStart, Output::kAction);
  on(replay->add_subcommand("stop", "stop replaying"), daemon::Command::kReplayStop,
     Output::kAction);

  on(app.add_subcommand("pause", "pause the replay (the robot stops)"), daemon::Command::kPause,
     Output::kAction);
  on(app.add_subcommand("resume", "resume a paused replay"), daemon::Command::kResume,
     Output::kAction);
  on(app.add_subcommand("recover", "leave fault once its cause has cleared"),
     daemon::Command::kRecover, Output::kAction);

  std::string route_name;
  auto* routes = app.add_subcommand("routes", "the route store")->require_subcommand(1);
  auto* routes_list = routes->add_subcommand("list", "every route");
  jsonFlag(routes_list);
  on(routes_list, daemon::Command::kRoutesList, Output::kRouteList);
  auto* routes_show = routes->add_subcommand("show", "one route's header");
  routes_show->add_option("NAME", route_name, "route name")->required();
  jsonFlag(routes_show);
  on(routes_show, daemon::Command::kRoutesShow, Output::kObject);
  auto* routes_delete = routes->add_subcommand("delete", "delete a route");
  routes_delete->add_option("NAME", route_name, "route name")->required();
  on(routes_delete, daemon::Command::kRoutesDelete, Output::kAction);

  std::string dump_out;
  std::optional<double> dump_since_s;
  auto* dump = app.add_subcommand("dump-log", "write the flight recorder to an MCAP file");
  dump->add_option("--out", dump_out, "the .mcap file to write")->required();
  dump->add_option("--since", dump_since_s, "only the last S seconds");
  on(dump, daemon::Command::kDumpLog, Output::kAction);

  std::string press;
  std::string fault_kind;
  double fault_for_s = 0.0;
  double heading_deg = 0.0;
  double lateral_m = 0.0;
  auto* sim =
      app.add_subcommand("sim", "the simulated robot (divsd --sim only)")->require_subcommand(1);
  auto* sim_button = sim->add_subcommand("button", "press the teach button");
  sim_button->add_option("PRESS", press, "short or long")->required();
  on(sim_button, daemon::Command::kSimButton, Output::kAction);
  auto* sim_fault = sim->add_subcommand("fault", "inject a fault");
  sim_fault
      ->add_option("KIND", fault_kind,
                   "camera_stale, odometry_stale, heartbeat_lost, bus_off or camera_blank")
      ->required();
  sim_fault->add_option("--for", fault_for_s, "seconds the fault lasts")->required();
  on(sim_fault, daemon::Command::kSimFault, Output::kAction);
  auto* sim_place = sim->add_subcommand("place", "move the robot relative to the route start");
  sim_place->add_option("--heading-deg", heading_deg, "heading offset, degrees, + = left");
  sim_place->add_option("--lateral-m", lateral_m, "lateral offset, metres, + = left");
  on(sim_place, daemon::Command::kSimPlace, Output::kAction);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(kExitRefused, usageError(app, e) + " (divsctl --help lists the commands)");
  }
  if (!command) {
    return fail(kExitRefused, "no command given (divsctl --help lists the commands)");
  }

  switch (*command) {
    case daemon::Command::kTeachStart:
      if (!teach_name.empty()) {
        args["name"] = teach_name;
      }
      break;
    case daemon::Command::kReplayStart:
      if (!replay_route.empty()) {
        args["route"] = replay_route;
      }
      if (replay_force) {
        args["force"] = true;
      }
      // The start check may wait for camera views: the daemon refuses a start it could not
      // answer within our wait, rather than drive off after we reported no answer.
      args["timeout_s"] = timeout_s;
      break;
    case daemon::Command::kRoutesShow:
    case daemon::Command::kRoutesDelete:
      args["name"] = route_name;
      break;
    case daemon::Command::kDumpLog: {
      // The daemon has its own working directory: send the path absolute.
      std::error_code ec;
      const auto absolute = std::filesystem::absolute(dump_out, ec);
      args["out"] = ec ? dump_out : absolute.lexically_normal().string();
      if (dump_since_s) {
        args["since_s"] = *dump_since_s;
      }
      break;
    }
    case daemon::Command::kSimButton:
      args["press"] = press;
      break;
    case daemon::Command::kSimFault:
      args["kind"] = fault_kind;
      args["for_s"] = fault_for_s;
      break;
    case daemon::Command::kSimPlace:
      args["heading_deg"] = heading_deg;
      args["lateral_m"] = lateral_m;
      break;
    default:
      break;
  }

  const auto id = static_cast<std::int64_t>(::getpid());
  const std::string request = daemon::requestLine(id, *command, args);
  // The daemon checks again; checking here says what is wrong even with no daemon around.
  const auto local = daemon::parseRequest(request);
  if (const auto* error = std::get_if<daemon::ControlError>(&local)) {
    return fail(kExitRefused, error->message);
  }

  const auto path = socketPath(socket_option);
  const auto deadline = Clock::now() + std::chrono::microseconds(
                                           static_cast<long long>(std::llround(timeout_s * 1e6)));
  const Exchange exchanged = exchange(path, request, deadline, timeout_s);
  if (exchanged.status != kExitOk) {
    return fail(exchanged.status, exchanged.message);
  }
  const auto parsed = daemon::parseReply(exchanged.reply);
  if (const auto* why = std::get_if<std::string>(&parsed)) {
    return fail(kExitBadReply, "bad reply from " + path.string() + ": " + *why);
  }
  const auto& reply = std::get<daemon::ParsedReply>(parsed);
  if (const auto* error = std::get_if<daemon::ControlError>(&reply.reply)) {
    if (error->code == daemon::ErrorCode::kRefused) {
      return fail(kExitRefused, error->message);
    }
    return fail(kExitRefused,
                std::string(daemon::errorCodeName(error->code)) + ": " + error->message);
  }
  if (reply.id != id) {
    return fail(kExitBadReply, "the reply from " + path.string() + " answers another request");
  }
  const json& result = std::get<json>(reply.reply);
  std::string text;
  if (json_output) {
    text = result.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
  } else {
    switch (output) {
      case Output::kStatus:
        text = divsnav::divsctl::formatStatus(result);
        break;
      case Output::kRouteList:
        text = divsnav::divsctl::formatRouteList(result);
        break;
      case Output::kObject:
        text = divsnav::divsctl::formatObject(result);
        break;
      case Output::kAction:
        text = divsnav::divsctl::formatAction(result);
        break;
    }
  }
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0) {
    return fail(kExitBadReply, "cannot write the output");
  }
  return kExitOk;
}

}  // namespace

// The edge: an exception run() lets through (CLI11, std::bad_alloc) becomes one line and exit
// status 1 rather than std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "divsctl: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "divsctl: unknown exception\n";
  }
  return 1;
}
