// divsctl, the binary, against a ControlServer in this process that answers from a script:
// exit status 0/1/2/3, --json passes the result through, human output holds the key fields,
// and every command sends what DESIGN.md §4 names.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "divsnav/daemon/control_server.h"
#include "scratch_dir.h"

extern char** environ;

namespace divsnav::daemon {
namespace {

using nlohmann::json;

const json kStatus = json::parse(R"({
  "mode": "replaying", "route": "hall", "progress_m": 12.5, "route_length_m": 40,
  "estimate": {"shift_columns": -3.5, "confidence": 0.82, "delta_theta_deg": 1.25,
               "delta_y_m": 0.031, "teach_index": 123},
  "faults": [{"kind": "camera_stale", "since_s": 3.2, "reason": "no frame for 250 ms"}],
  "last_fault": {"kind": "bus_off", "reason": "CAN bus-off", "zero_command_after_ms": 12.5},
  "loop": {"rate_hz": 50.0, "period_jitter_p99_us": 45, "period_jitter_max_us": 120,
           "overruns": 0, "capture_to_command_p99_us": 310},
  "sim": {"lateral_error_m": 0.021, "heading_error_deg": 0.5, "along_track_error_m": 0.1,
          "operator_done": true}
})");

const json kRoutes = json::parse(R"([
  {"name": "hall", "length_m": 40.0, "frames": 812, "created": "2026-12-17T21:00:00Z",
   "complete": true},
  {"name": "lab_2", "length_m": 3.25, "frames": 70, "created": "2026-12-17T22:00:00Z",
   "complete": false}
])");

class ScriptedHandler : public ControlHandler {
 public:
  ControlReply handle(const ControlRequest& request) override {
    std::lock_guard<std::mutex> lock(mutex_);
    requests_.push_back(request);
    switch (request.cmd) {
      case Command::kStatus:
        return kStatus;
      case Command::kRoutesList:
        return kRoutes;
      case Command::kRoutesShow:
        if (request.args.at("name") == "hall") {
          return json{{"name", "hall"}, {"frames", 812}, {"divs", {{"w", 5}, {"d", 64}}}};
        }
        return refused("no route named " + request.args.at("name").get<std::string>());
      case Command::kTeachStart:
        return json{{"message", "teaching route hall"}, {"route", "hall"}};
      case Command::kRecover:
        return ControlError{ErrorCode::kInternal, "scripted internal error"};
      default:
        return json::object();
    }
  }
  std::vector<ControlRequest> requests() {
    std::lock_guard<std::mutex> lock(mutex_);
    return requests_;
  }

 private:
  std::mutex mutex_;
  std::vector<ControlRequest> requests_;
};

struct Outcome {
  int status = -1;
  std::string out;
  std::string err;
};

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class DivsctlTest : public ::testing::Test {
 protected:
  void TearDown() override {
    if (thread_.joinable()) {
      server_->requestStop();
      thread_.join();
    }
    server_.reset();
  }

  std::filesystem::path socket() const { return dir_ / "divsd.sock"; }

  void startServer() {
    server_ = std::make_unique<ControlServer>(handler_);
    const auto error = server_->listen(socket());
    ASSERT_FALSE(error) << *error;
    thread_ = std::thread([this] { (void)server_->run(); });
  }

  // Runs divsctl with \a args; the environment is only \a env (plus PATH).
  Outcome divsctl(const std::vector<std::string>& args, const std::vector<std::string>& env = {},
                  const std::filesystem::path& cwd = {}) {
    std::vector<std::string> argv_s = {DIVSCTL};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) {
      argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    std::vector<std::string> env_s = env;
    env_s.emplace_back("PATH=/usr/bin:/bin");
    std::vector<char*> envp;
    for (auto& e : env_s) {
      envp.push_back(e.data());
    }
    envp.push_back(nullptr);
    const auto out_path = dir_ / "stdout";
    const auto err_path = dir_ / "stderr";
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0600);
    posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0600);
    if (!cwd.empty()) {
      posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
    }
    pid_t pid = 0;
    Outcome run;
    if (::posix_spawn(&pid, DIVSCTL, &actions, nullptr, argv.data(), envp.data()) != 0) {
      ADD_FAILURE() << "cannot start " << DIVSCTL;
      posix_spawn_file_actions_destroy(&actions);
      return run;
    }
    posix_spawn_file_actions_destroy(&actions);
    int wstatus = 0;
    ::waitpid(pid, &wstatus, 0);
    run.status = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
    run.out = slurp(out_path);
    run.err = slurp(err_path);
    return run;
  }

  Outcome ctl(const std::vector<std::string>& args) {
    std::vector<std::string> full = {"--socket", socket().string()};
    full.insert(full.end(), args.begin(), args.end());
    return divsctl(full);
  }

  divsnav::test::ScratchDir dir_{"divsctl-test"};
  ScriptedHandler handler_;
  std::unique_ptr<ControlServer> server_;
  std::thread thread_;
};

void expectOneLine(const std::string& text) {
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.find('\n'), text.size() - 1) << text;
}

TEST_F(DivsctlTest, StatusJsonPassesTheResultThrough) {
  startServer();
  const Outcome r = ctl({"status", "--json"});
  EXPECT_EQ(r.status, 0) << r.err;
  expectOneLine(r.out);
  EXPECT_EQ(json::parse(r.out), kStatus);
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto requests = handler_.requests();
  ASSERT_EQ(requests.size(), 1U);
  EXPECT_EQ(requests[0].cmd, Command::kStatus);
  EXPECT_TRUE(requests[0].args.empty());
}

TEST_F(DivsctlTest, StatusHumanSummaryHasTheKeyFields) {
  startServer();
  const Outcome r = ctl({"status"});
  EXPECT_EQ(r.status, 0) << r.err;
  for (const char* field :
       {"mode: replaying", "route: hall (12.50 / 40.00 m)", "shift -3.50 columns",
        "confidence 0.82", "1.25 deg", "0.031 m", "teach frame 123", "camera_stale",
        "no frame for 250 ms", "bus_off", "12.5 ms", "50.0 Hz", "p99 45 us", "max 120 us",
        "0 overruns", "capture-to-command p99 310 us", "lateral error 0.021 m", "operator done"}) {
    EXPECT_NE(r.out.find(field), std::string::npos) << field << " in:\n" << r.out;
  }
}

TEST_F(DivsctlTest, RoutesListTableAndJson) {
  startServer();
  const Outcome human = ctl({"routes", "list"});
  EXPECT_EQ(human.status, 0) << human.err;
  std::istringstream lines(human.out);
  std::string header;
  std::string first;
  std::string second;
  std::getline(lines, header);
  std::getline(lines, first);
  std::getline(lines, second);
  for (const char* column : {"NAME", "LENGTH_M", "FRAMES", "CREATED", "COMPLETE"}) {
    EXPECT_NE(header.find(column), std::string::npos) << header;
  }
  for (const char* cell : {"hall", "40.00", "812", "2026-12-17T21:00:00Z", "yes"}) {
    EXPECT_NE(first.find(cell), std::string::npos) << first;
  }
  for (const char* cell : {"lab_2", "3.25", "70", "no"}) {
    EXPECT_NE(second.find(cell), std::string::npos) << second;
  }
  // Columns line up: every row's FRAMES cell starts where the header's does.
  EXPECT_EQ(first.find("812"), header.find("FRAMES"));
  const Outcome machine = ctl({"routes", "list", "--json"});
  EXPECT_EQ(machine.status, 0);
  expectOneLine(machine.out);
  EXPECT_EQ(json::parse(machine.out), kRoutes);
}

TEST_F(DivsctlTest, RoutesShowAndRefusal) {
  startServer();
  const Outcome shown = ctl({"routes", "show", "hall"});
  EXPECT_EQ(shown.status, 0) << shown.err;
  EXPECT_NE(shown.out.find("frames: 812"), std::string::npos) << shown.out;
  const Outcome machine = ctl({"routes", "show", "hall", "--json"});
  EXPECT_EQ(json::parse(machine.out).at("divs").at("d"), 64);

  const Outcome missing = ctl({"routes", "show", "nowhere"});
  EXPECT_EQ(missing.status, 2);
  EXPECT_TRUE(missing.out.empty()) << missing.out;
  expectOneLine(missing.err);
  EXPECT_NE(missing.err.find("no route named nowhere"), std::string::npos) << missing.err;
}

TEST_F(DivsctlTest, OtherDaemonErrorsExit2WithTheirCode) {
  startServer();
  const Outcome r = ctl({"recover"});
  EXPECT_EQ(r.status, 2);
  expectOneLine(r.err);
  EXPECT_NE(r.err.find("internal: scripted internal error"), std::string::npos) << r.err;
}

TEST_F(DivsctlTest, EveryCommandSendsItsNameAndArguments) {
  startServer();
  const std::filesystem::path cwd = dir_;
  struct Case {
    std::vector<std::string> args;
    std::string cmd;
    json expected_args;
  };
  const std::vector<Case> cases = {
      {{"teach", "start", "hall"}, "teach.start", {{"name", "hall"}}},
      {{"teach", "start"}, "teach.start", json::object()},
      {{"teach", "stop"}, "teach.stop", json::object()},
      // (a replay start says how long divsctl waits for the answer: --timeout, 5 s by default)
      {{"replay", "start"}, "replay.start", {{"timeout_s", 5.0}}},
      {{"replay", "start", "latest"}, "replay.start", {{"route", "latest"}, {"timeout_s", 5.0}}},
      {{"replay", "start", "hall", "--timeout", "12.5"},
       "replay.start",
       {{"route", "hall"}, {"timeout_s", 12.5}}},
      {{"replay", "stop"}, "replay.stop", json::object()},
      {{"pause"}, "pause", json::object()},
      {{"resume"}, "resume", json::object()},
      {{"routes", "delete", "lab_2"}, "routes.delete", {{"name", "lab_2"}}},
      {{"dump-log", "--out", "/var/tmp/x.mcap"}, "dump-log", {{"out", "/var/tmp/x.mcap"}}},
      {{"dump-log", "--out", "sub/../log.mcap", "--since", "30"},
       "dump-log",
       {{"out", (cwd / "log.mcap").string()}, {"since_s", 30.0}}},
      {{"sim", "button", "short"}, "sim.button", {{"press", "short"}}},
      {{"sim", "button", "long"}, "sim.button", {{"press", "long"}}},
      {{"sim", "fault", "bus_off", "--for", "2.5"},
       "sim.fault",
       {{"kind", "bus_off"}, {"for_s", 2.5}}},
      {{"sim", "place", "--heading-deg", "5", "--lateral-m", "-0.2"},
       "sim.place",
       {{"heading_deg", 5.0}, {"lateral_m", -0.2}}},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = {"--socket", socket().string()};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const Outcome r = divsctl(args, {}, cwd);
    EXPECT_EQ(r.status, 0) << c.cmd << ": " << r.err;
    const auto requests = handler_.requests();
    ASSERT_FALSE(requests.empty());
    EXPECT_EQ(commandName(requests.back().cmd), c.cmd);
    EXPECT_EQ(requests.back().args, c.expected_args) << c.cmd;
  }
  EXPECT_EQ(handler_.requests().size(), cases.size());
  // A result's "message" is what a changing command prints; others print nothing.
  EXPECT_EQ(ctl({"teach", "start"}).out, "teaching route hall\n");
  EXPECT_EQ(ctl({"pause"}).out, "");
  EXPECT_EQ(divsctl({"pause", "--socket", socket().string()}).status, 0) << "options after it";
}

TEST_F(DivsctlTest, BadUsageExits2WithoutAskingTheDaemon) {
  startServer();
  const std::vector<std::vector<std::string>> cases = {
      {},
      {"bogus"},
      {"teach"},
      {"routes", "show"},
      {"routes", "show", "../etc/passwd"},
      {"routes", "delete", "latest"},
      {"teach", "start", "a.b"},
      {"sim", "button", "medium"},
      {"sim", "fault", "camera_stale"},
      {"sim", "fault", "low_confidence", "--for", "1"},
      {"sim", "fault", "camera_stale", "--for", "-1"},
      {"sim", "place", "--heading-deg", "400"},
      {"sim", "place", "--heading-deg", "nan"},
      {"dump-log"},
      {"dump-log", "--out", "x.mcap", "--since", "-5"},
      {"status", "--bogus"},
      {"status", "extra"},
      {"--timeout", "0", "status"},
  };
  for (const auto& args : cases) {
    const Outcome r = ctl(args);
    std::string joined;
    for (const auto& a : args) {
      joined += a + " ";
    }
    EXPECT_EQ(r.status, 2) << joined << r.err;
    expectOneLine(r.err);
    EXPECT_EQ(r.err.rfind("divsctl: ", 0), 0U) << r.err;
  }
  EXPECT_TRUE(handler_.requests().empty());
}

TEST_F(DivsctlTest, NoDaemonExits3AndNamesTheSocket) {
  const Outcome missing = ctl({"status"});
  EXPECT_EQ(missing.status, 3);
  expectOneLine(missing.err);
  EXPECT_NE(missing.err.find(socket().string()), std::string::npos) << missing.err;

  {  // a stale socket file: nobody listening
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strcpy(address.sun_path, socket().c_str());
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
    ::close(fd);
  }
  const Outcome stale = ctl({"pause"});
  EXPECT_EQ(stale.status, 3);
  EXPECT_NE(stale.err.find("Connection refused"), std::string::npos) << stale.err;
}

TEST_F(DivsctlTest, SilentDaemonTimesOutWith3) {
  // Listening, never accepting or answering.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strcpy(address.sun_path, socket().c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome r = ctl({"--timeout", "0.3", "status"});
  const auto took = std::chrono::steady_clock::now() - t0;
  ::close(fd);
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.err.find("no reply from divsd on " + socket().string() + " within 0.3 s"),
            std::string::npos)
      << r.err;
  EXPECT_GE(took, std::chrono::milliseconds(300));
  EXPECT_LT(took, std::chrono::seconds(3));
}

TEST_F(DivsctlTest, GarbageReplyExits1) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strcpy(address.sun_path, socket().c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  std::thread fake([fd] {
    const int client = ::accept(fd, nullptr, nullptr);
    if (client >= 0) {
      // Take the whole request first: closing before divsctl has sent it would be a broken
      // pipe (a vanished daemon, exit 3), not a garbled reply.
      char c = 0;
      while (::read(client, &c, 1) == 1 && c != '\n') {
      }
      const char reply[] = "HTTP/1.0 200 OK\n";
      [[maybe_unused]] const auto n = ::write(client, reply, sizeof(reply) - 1);
      ::close(client);
    }
  });
  const Outcome r = ctl({"status"});
  fake.join();
  ::close(fd);
  EXPECT_EQ(r.status, 1);
  expectOneLine(r.err);
  EXPECT_NE(r.err.find("bad reply"), std::string::npos) << r.err;
}

TEST_F(DivsctlTest, SocketPathFromOptionThenEnvironment) {
  startServer();
  const std::string ours = socket().string();
  const std::string elsewhere = (dir_ / "elsewhere.sock").string();
  // $DIVSD_SOCKET
  EXPECT_EQ(divsctl({"status", "--json"}, {"DIVSD_SOCKET=" + ours}).status, 0);
  // --socket wins over $DIVSD_SOCKET
  EXPECT_EQ(divsctl({"--socket", ours, "status"}, {"DIVSD_SOCKET=" + elsewhere}).status, 0);
  EXPECT_EQ(divsctl({"--socket", elsewhere, "status"}, {"DIVSD_SOCKET=" + ours}).status, 3);
  // $RUNTIME_DIRECTORY (systemd: the first of a colon-separated list)
  EXPECT_EQ(divsctl({"status"}, {"RUNTIME_DIRECTORY=" + dir_.string() + ":/run/other"}).status, 0);
  // $DIVSD_SOCKET wins over $RUNTIME_DIRECTORY
  const Outcome r =
      divsctl({"status"}, {"DIVSD_SOCKET=" + elsewhere, "RUNTIME_DIRECTORY=" + dir_.string()});
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.err.find(elsewhere), std::string::npos) << r.err;
}

}  // namespace
}  // namespace divsnav::daemon
