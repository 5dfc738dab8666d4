#pragma once
// Runs divsd as a child process for end-to-end tests, and divsctl against it.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace divsnav::test {

/// What a finished command gave.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs \a argv to completion, capturing stdout and stderr (through temporary files).
inline CommandResult runCommand(const std::vector<std::string>& argv,
                                const std::filesystem::path& scratch) {
  const std::filesystem::path out = scratch / "cmd.out";
  const std::filesystem::path err = scratch / "cmd.err";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (const std::string& a : argv) {
    args.push_back(const_cast<char*>(a.c_str()));
  }
  args.push_back(nullptr);
  pid_t pid = 0;
  CommandResult r;
  if (posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ) != 0) {
    posix_spawn_file_actions_destroy(&actions);
    r.err = "cannot run " + argv[0];
    return r;
  }
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

/// divsd in a temporary directory (state, runtime and logs all in it), with divsctl to talk to
/// it. The binaries' paths are compiled in (DIVSD_PATH, DIVSCTL_PATH: set by CMake).
class DivsdProcess {
 public:
  explicit DivsdProcess(std::filesystem::path dir) : dir_(std::move(dir)) {
    std::filesystem::create_directories(dir_);
  }
  ~DivsdProcess() { kill(SIGKILL); }
  DivsdProcess(const DivsdProcess&) = delete;
  DivsdProcess& operator=(const DivsdProcess&) = delete;

  static std::string divsd() { return DIVSD_PATH; }
  static std::string divsctl() { return DIVSCTL_PATH; }

  /// Starts divsd with \a extra arguments (e.g. --sim FILE --sim-speed K); waits until its
  /// socket answers `status`. \return false (with the log in the failure) when it does not.
  bool start(const std::vector<std::string>& extra,
             std::chrono::seconds timeout = std::chrono::seconds(30)) {
    const std::string logs = logs_dir_.empty() ? dir_.string() : logs_dir_.string();
    std::vector<std::string> argv = {divsd(),       "--state-dir", dir_.string(), "--runtime-dir",
                                     dir_.string(), "--logs-dir",  logs};
    argv.insert(argv.end(), extra.begin(), extra.end());
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string log = (dir_ / "divsd.log").string();
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    std::vector<char*> args;
    for (const std::string& a : argv) {
      args.push_back(const_cast<char*>(a.c_str()));
    }
    args.push_back(nullptr);
    const int r = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (r != 0) {
      pid_ = -1;
      return false;
    }
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (!alive()) {
        return false;
      }
      if (ctl({"status", "--json"}).exit_code == 0) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  /// divsctl --socket … ARGS.
  CommandResult ctl(const std::vector<std::string>& args) const {
    std::vector<std::string> argv = {divsctl(), "--socket", socket().string()};
    argv.insert(argv.end(), args.begin(), args.end());
    return runCommand(argv, dir_);
  }

  /// `divsctl status --json`, parsed (an empty object when it fails).
  nlohmann::json status() const {
    const CommandResult r = ctl({"status", "--json"});
    if (r.exit_code != 0) {
      return nlohmann::json::object();
    }
    return nlohmann::json::parse(r.out, nullptr, false);
  }

  /// Polls status until \a done(status) or \a timeout. \return the last status.
  std::optional<nlohmann::json> waitFor(const std::function<bool(const nlohmann::json&)>& done,
                                        std::chrono::seconds timeout) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    nlohmann::json s;
    while (std::chrono::steady_clock::now() < end) {
      s = status();
      if (!s.is_discarded() && !s.empty() && done(s)) {
        return s;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return std::nullopt;
  }

  bool alive() const {
    if (pid_ <= 0) {
      return false;
    }
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      pid_ = -1;
      return false;
    }
    return true;
  }
  void kill(int signal) {
    if (pid_ > 0) {
      ::kill(pid_, signal);
    }
  }
  /// Waits for the process to end. \return its exit status (−1 when it did not end in time).
  int wait(std::chrono::seconds timeout = std::chrono::seconds(10)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (!alive()) {
        return exit_status_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  std::string log() const {
    std::ifstream in(dir_ / "divsd.log");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::filesystem::path socket() const { return dir_ / "divsd.sock"; }
  /// The running process's id (≤ 0 when none).
  pid_t pid() const { return pid_; }
  const std::filesystem::path& dir() const { return dir_; }
  /// The flight recorder's directory for the next start() (default: dir()).
  void setLogsDir(std::filesystem::path logs) { logs_dir_ = std::move(logs); }

 private:
  std::filesystem::path dir_;
  std::filesystem::path logs_dir_;
  mutable pid_t pid_ = -1;
  mutable int exit_status_ = -1;
};

}  // namespace divsnav::test
