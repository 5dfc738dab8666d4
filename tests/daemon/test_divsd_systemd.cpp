// divsd as systemd runs it (Type=notify, WatchdogSec=, divsd.socket), on its simulated robot,
// with systemd's side faked: a datagram socket as $NOTIFY_SOCKET that collects what divsd
// sends, $WATCHDOG_USEC, and a listening socket passed as fd 3 with $LISTEN_FDS/$LISTEN_PID.
// (The real thing, systemd as PID 1 on the real drivers, is the `system` boot test.)

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "divsd_process.h"
#include "scratch_dir.h"

namespace divsnav::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string scenario() {
  return std::string(DIVSNAV_SOURCE_DIR) + "/tests/daemon/scenarios/short_corridor.toml";
}

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

sockaddr_un unixAddress(const std::filesystem::path& path) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  return address;
}

/// systemd's notification socket: receives divsd's sd_notify() datagrams, timestamped.
class NotifySocket {
 public:
  explicit NotifySocket(std::filesystem::path path) : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    const sockaddr_un address = unixAddress(path_);
    ok_ =
        fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  [[nodiscard]] bool ok() const { return ok_; }
  const std::filesystem::path& path() const { return path_; }
  struct Message {
    Clock::time_point at;
    std::string text;
  };
  /// Collects messages until one contains \a needle or \a timeout passes. \return found.
  bool waitFor(const std::string& needle, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) {
        continue;
      }
      char buffer[4096];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, MSG_DONTWAIT);
      if (n <= 0) {
        continue;
      }
      messages_.push_back({Clock::now(), std::string(buffer, static_cast<std::size_t>(n))});
      if (messages_.back().text.find(needle) != std::string::npos) {
        return true;
      }
    }
    return false;
  }
  /// Collects for \a duration. \return how many of the messages in it contained \a needle.
  int count(const std::string& needle, std::chrono::milliseconds duration) {
    const std::size_t first = messages_.size();
    (void)waitFor("\x01never", duration);
    int n = 0;
    for (std::size_t i = first; i < messages_.size(); ++i) {
      n += messages_[i].text.find(needle) != std::string::npos ? 1 : 0;
    }
    return n;
  }
  [[nodiscard]] std::string all() const {
    std::string out;
    for (const Message& m : messages_) {
      out += "[" + m.text + "] ";
    }
    return out;
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  bool ok_ = false;
  std::vector<Message> messages_;
};

/// The environment systemd gives a Type=notify service with WatchdogSec=, for the divsd the
/// scope starts.
class SystemdEnvironment {
 public:
  SystemdEnvironment(const NotifySocket& notify, std::chrono::microseconds watchdog) {
    ::setenv("NOTIFY_SOCKET", notify.path().c_str(), 1);
    ::setenv("WATCHDOG_USEC", std::to_string(watchdog.count()).c_str(), 1);
  }
  ~SystemdEnvironment() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
  }
  SystemdEnvironment(const SystemdEnvironment&) = delete;
  SystemdEnvironment& operator=(const SystemdEnvironment&) = delete;
};

TEST(DivsdSystemd, ReadyStatusWatchdogPingsAndStopping) {
  const ScratchDir dir("divsd-notify");
  NotifySocket notify(dir / "notify.sock");
  ASSERT_TRUE(notify.ok());
  DivsdProcess d(dir / "d");
  {
    // GIVEN divsd started as a Type=notify service with a 1 s watchdog
    SystemdEnvironment env(notify, 1s);
    ASSERT_TRUE(d.start({"--sim", scenario()})) << d.log();
  }
  // THEN it says READY=1 with its mode, and pings the watchdog several times a second
  ASSERT_TRUE(notify.waitFor("READY=1", 30s)) << notify.all() << d.log();
  EXPECT_NE(notify.all().find("READY=1\nSTATUS=idle"), std::string::npos) << notify.all();
  EXPECT_GE(notify.count("WATCHDOG=1", 2000ms), 4) << notify.all();
  // WHEN a teach starts THEN STATUS= follows the mode and names the route
  const CommandResult teach = d.ctl({"teach", "start", "corridor"});
  ASSERT_EQ(teach.exit_code, 0) << teach.err;
  EXPECT_TRUE(notify.waitFor("STATUS=teaching route 'corridor'", 5s)) << notify.all();
  // WHEN systemd stops it (SIGTERM) THEN STOPPING=1, and it exits 0
  d.kill(SIGTERM);
  EXPECT_TRUE(notify.waitFor("STOPPING=1", 10s)) << notify.all();
  EXPECT_EQ(d.wait(20s), 0) << d.log();
  EXPECT_NE(d.log().find("watchdog: 1.0 s"), std::string::npos) << d.log();
}

TEST(DivsdSystemd, AFrozenCommandLoopStopsTheWatchdogPings) {
  const ScratchDir dir("divsd-freeze");
  NotifySocket notify(dir / "notify.sock");
  ASSERT_TRUE(notify.ok());
  DivsdProcess d(dir / "d");
  {
    SystemdEnvironment env(notify, 1s);
    // GIVEN the test-only trigger: the command loop stops turning 5 s after the start
    ASSERT_TRUE(d.start({"--sim", scenario(), "--test-freeze-command-loop-after", "5"})) << d.log();
  }
  ASSERT_TRUE(notify.waitFor("READY=1", 30s)) << notify.all() << d.log();
  EXPECT_GE(notify.count("WATCHDOG=1", 1000ms), 2) << "pings before the freeze: " << notify.all();
  // THEN, once frozen, the log names the stuck loop (half the watchdog's time after the last
  // ping) and no ping comes any more: systemd would kill it after WatchdogSec
  const auto end = Clock::now() + 30s;
  while (d.log().find("watchdog: no progress of the command loop") == std::string::npos &&
         Clock::now() < end) {
    (void)notify.count("", 200ms);
  }
  ASSERT_NE(d.log().find("watchdog: no progress of the command loop"), std::string::npos)
      << d.log();
  EXPECT_EQ(notify.count("WATCHDOG=1", 3000ms), 0) << notify.all();
  // AND a SIGTERM still ends it (the stop ends the freeze; the zero set-point goes out)
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(30s), 0) << d.log();
}

TEST(DivsdSystemd, TheTestOnlyFreezeIsNotInTheHelp) {
  const ScratchDir dir("divsd-help");
  const CommandResult help = runCommand({DivsdProcess::divsd(), "--help"}, dir);
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--sim"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find("freeze"), std::string::npos) << help.out;
}

/// divsd with \a fd passed as systemd's socket activation passes it (fd 3, LISTEN_FDS=1,
/// LISTEN_PID = divsd's pid), its output in DIR/divsd.log. \return the pid.
pid_t startActivated(int fd, const std::filesystem::path& dir) {
  const std::string log = (dir / "divsd.log").string();
  const std::vector<std::string> argv = {DivsdProcess::divsd(), "--state-dir", dir.string(),
                                         "--runtime-dir",       dir / "run",   "--logs-dir",
                                         dir.string(),          "--sim",       scenario()};
  std::filesystem::create_directories(dir / "run");
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    ::dup2(out, 1);
    ::dup2(out, 2);
    ::dup2(fd, 3);
    ::setenv("LISTEN_FDS", "1", 1);
    ::setenv("LISTEN_PID", std::to_string(::getpid()).c_str(), 1);
    std::vector<char*> args;
    for (const std::string& a : argv) {
      args.push_back(const_cast<char*>(a.c_str()));
    }
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

int waitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(20ms);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return -1;
}

TEST(DivsdSystemd, ServesOnTheSocketSystemdPasses) {
  const ScratchDir dir("divsd-activated");
  // GIVEN a listening socket made by "systemd" (divsd.socket) at a path of its choosing
  const std::filesystem::path path = dir / "activated.sock";
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  const sockaddr_un address = unixAddress(path);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::listen(fd, 8), 0);
  const pid_t pid = startActivated(fd, dir);
  ::close(fd);
  // THEN divsctl gets answers on it, and divsd made no socket of its own
  CommandResult status;
  const auto end = Clock::now() + 30s;
  do {
    std::this_thread::sleep_for(100ms);
    status =
        runCommand({DivsdProcess::divsctl(), "--socket", path.string(), "status", "--json"}, dir);
  } while (status.exit_code != 0 && Clock::now() < end);
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("\"mode\":\"idle\""), std::string::npos) << status.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "run" / "divsd.sock"));
  ::kill(pid, SIGTERM);
  EXPECT_EQ(waitExit(pid, 30s), 0);
  // AND the socket file is systemd's: divsd leaves it in place
  EXPECT_TRUE(std::filesystem::exists(path));
  const std::string log = readFile(dir / "divsd.log");
  EXPECT_NE(log.find("(from systemd)"), std::string::npos) << log;
}

TEST(DivsdSystemd, RefusesAPassedSocketThatIsNotAControlSocket) {
  const ScratchDir dir("divsd-activated-bad");
  // GIVEN socket activation that passes a datagram socket
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM, 0);
  const pid_t pid = startActivated(fd, dir);
  ::close(fd);
  // THEN divsd does not start: exit 1 and one clear line
  EXPECT_EQ(waitExit(pid, 30s), 1);
  const std::string log = readFile(dir / "divsd.log");
  EXPECT_NE(log.find("not a listening Unix stream socket"), std::string::npos) << log;
}

}  // namespace
}  // namespace divsnav::test
