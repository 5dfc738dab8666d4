// The service watchdog's decision (ProgressWatchdog) and systemd's socket activation handoff
// (activatedControlSocket), without systemd: the environment it would set is faked.

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "progress_watchdog.h"
#include "systemd_notifier.h"

namespace divsnav::daemon {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(ProgressWatchdog, PingsOnlyWhenEveryLoopAdvancedSinceTheLastPing) {
  // GIVEN two watched loops, a minimum interval of 100 ms
  std::atomic<std::uint64_t> a{5};
  std::atomic<std::uint64_t> b{7};
  ProgressWatchdog w;
  w.watch("a", a);
  w.watch("b", b);
  w.start(100 * kMs, 0);
  // WHEN nothing moved THEN no ping, and both are named stalled
  EXPECT_FALSE(w.poll(200 * kMs));
  EXPECT_EQ(w.stalledLoops(), "a, b");
  // WHEN only a moved THEN still no ping: b is stuck
  a.fetch_add(1);
  EXPECT_FALSE(w.poll(300 * kMs));
  EXPECT_EQ(w.stalledLoops(), "b");
  // WHEN b moves too THEN a ping, and both counts become the new reference
  b.fetch_add(3);
  EXPECT_TRUE(w.poll(310 * kMs));
  EXPECT_EQ(w.sinceLastPingNs(350 * kMs), 40 * kMs);
  EXPECT_EQ(w.stalledLoops(), "a, b");
  // AND a moves again, b does not: no ping however long
  a.fetch_add(1);
  EXPECT_FALSE(w.poll(10'000 * kMs));
}

TEST(ProgressWatchdog, NoPingFasterThanTheInterval) {
  std::atomic<std::uint64_t> a{0};
  ProgressWatchdog w;
  w.watch("a", a);
  w.start(100 * kMs, 0);
  a.fetch_add(1);
  EXPECT_FALSE(w.poll(50 * kMs));  // advanced, but too soon
  EXPECT_TRUE(w.poll(100 * kMs));
  a.fetch_add(1);
  EXPECT_FALSE(w.poll(150 * kMs));
  EXPECT_TRUE(w.poll(200 * kMs));
}

TEST(ProgressWatchdog, UnarmedNeverPings) {
  std::atomic<std::uint64_t> a{0};
  ProgressWatchdog w;
  w.watch("a", a);
  a.fetch_add(1);
  EXPECT_FALSE(w.poll(1'000 * kMs));
}

/// Runs \a body in a child process (the LISTEN_* variables name a pid and fd 3) and returns
/// its exit status; the body's checks are its exit code.
template <typename Body>
int inChild(Body body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::_exit(body());
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// Puts \a fd at SD_LISTEN_FDS_START (3) with LISTEN_FDS=\a count, LISTEN_PID=this process, as
/// systemd does before it executes the service.
void passAsSystemd(int fd, int count) {
  if (fd != 3) {
    ::dup2(fd, 3);
    ::close(fd);
  }
  ::setenv("LISTEN_FDS", std::to_string(count).c_str(), 1);
  ::setenv("LISTEN_PID", std::to_string(::getpid()).c_str(), 1);
}

int listeningUnixSocket(const std::filesystem::path& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  ::unlink(path.c_str());
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      ::listen(fd, 4) != 0) {
    return -1;
  }
  return fd;
}

TEST(ActivatedControlSocket, NoneWithoutSystemd) {
  EXPECT_EQ(inChild([] {
              ::unsetenv("LISTEN_FDS");
              ::unsetenv("LISTEN_PID");
              int fd = 7;
              return !activatedControlSocket(&fd) && fd == -1 ? 0 : 1;
            }),
            0);
}

TEST(ActivatedControlSocket, TakesTheListeningUnixSocketAndUnsetsTheVariables) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("divsd-act-" + std::to_string(::getpid()));
  EXPECT_EQ(inChild([&path] {
              const int s = listeningUnixSocket(path);
              if (s < 0) {
                return 10;
              }
              passAsSystemd(s, 1);
              int fd = -1;
              if (activatedControlSocket(&fd)) {
                return 11;
              }
              if (fd != 3) {
                return 12;
              }
              // Nothing divsd starts inherits them.
              return std::getenv("LISTEN_FDS") == nullptr && std::getenv("LISTEN_PID") == nullptr
                         ? 0
                         : 13;
            }),
            0);
  std::filesystem::remove(path);
}

TEST(ActivatedControlSocket, IgnoresVariablesMeantForAnotherProcess) {
  EXPECT_EQ(inChild([] {
              int pair[2];
              ::socketpair(AF_UNIX, SOCK_STREAM, 0, pair);
              passAsSystemd(pair[0], 1);
              ::setenv("LISTEN_PID", std::to_string(::getpid() + 1).c_str(), 1);
              int fd = 7;
              return !activatedControlSocket(&fd) && fd == -1 ? 0 : 1;
            }),
            0);
}

TEST(ActivatedControlSocket, RefusesWhatIsNotAListeningUnixStreamSocket) {
  // A datagram socket, and a connected (not listening) stream socket: one clear error each.
  for (const int type : {SOCK_DGRAM, SOCK_STREAM}) {
    EXPECT_EQ(inChild([type] {
                int pair[2];
                ::socketpair(AF_UNIX, type, 0, pair);
                passAsSystemd(pair[0], 1);
                int fd = 7;
                const auto e = activatedControlSocket(&fd);
                if (!e || fd != -1) {
                  return 1;
                }
                return e->find("not a listening Unix stream socket") != std::string::npos ? 0 : 2;
              }),
              0)
        << "socket type " << type;
  }
}

TEST(ActivatedControlSocket, RefusesMoreThanOneSocket) {
  EXPECT_EQ(inChild([] {
              int pair[2];
              ::socketpair(AF_UNIX, SOCK_STREAM, 0, pair);
              ::dup2(pair[0], 3);
              ::dup2(pair[1], 4);
              passAsSystemd(3, 2);
              int fd = 7;
              const auto e = activatedControlSocket(&fd);
              return e && fd == -1 && e->find("2 sockets") != std::string::npos ? 0 : 1;
            }),
            0);
}

}  // namespace
}  // namespace divsnav::daemon
