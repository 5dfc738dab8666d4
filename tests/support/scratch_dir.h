#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

namespace divsnav::test {

/// \brief A fresh, empty directory for one test under the system's temporary directory,
/// removed with everything in it when the object goes out of scope — unless the test has
/// failed by then: it is kept for a look at what the test left, and its path is printed.
///
/// Named PREFIX-PID-N (N counts the scratch directories this process has made), so that suites
/// run side by side and no two tests share one; short, because a Unix socket's path inside it
/// must stay within 107 bytes. Declare it before anything that writes into it (a daemon
/// process, an open file), so that those end first.
class ScratchDir {
 public:
  explicit ScratchDir(std::string_view prefix) : path_(makePath(prefix)) {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);  // a previous run's, if a pid came round again
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    if (testing::Test::HasFailure()) {
      const testing::TestInfo* info = testing::UnitTest::GetInstance()->current_test_info();
      std::fprintf(stderr, "kept for the failed test %s.%s: %s\n",
                   info != nullptr ? info->test_suite_name() : "?",
                   info != nullptr ? info->name() : "?", path_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);  // best effort: a destructor must not throw
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ScratchDir(ScratchDir&&) = delete;
  ScratchDir& operator=(ScratchDir&&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// \brief Implicitly the directory, for whatever takes a path.
  operator const std::filesystem::path&() const { return path_; }  // NOLINT(*-explicit-*)
  [[nodiscard]] std::filesystem::path operator/(const std::filesystem::path& name) const {
    return path_ / name;
  }
  [[nodiscard]] std::string string() const { return path_.string(); }

 private:
  static std::filesystem::path makePath(std::string_view prefix) {
    static int made = 0;  // (tests of one process run one after another)
    return std::filesystem::temp_directory_path() /
           (std::string(prefix) + "-" + std::to_string(::getpid()) + "-" + std::to_string(made++));
  }

  std::filesystem::path path_;
};

}  // namespace divsnav::test
