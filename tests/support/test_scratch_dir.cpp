#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "scratch_dir.h"

namespace divsnav::test {
namespace {

namespace fs = std::filesystem;

TEST(ScratchDir, IsFreshAndGoneWithItsContentsAfterIt) {
  fs::path where;
  {
    // GIVEN a scratch directory
    const ScratchDir dir("divsnav-scratch-test");
    where = dir.path();
    // THEN it exists, empty, in the temporary directory, named by its prefix and this process
    ASSERT_TRUE(fs::is_directory(where));
    EXPECT_TRUE(fs::is_empty(where));
    EXPECT_EQ(where.parent_path(), fs::temp_directory_path());
    EXPECT_EQ(where.filename().string().rfind(
                  "divsnav-scratch-test-" + std::to_string(::getpid()) + "-", 0),
              0U)
        << where;
    // WHEN the test writes into it, files and folders
    fs::create_directories(dir / "a" / "b");
    std::ofstream(dir / "a" / "b" / "file.txt") << "x";
    std::ofstream(dir / "top.txt") << "y";
    ASSERT_TRUE(fs::exists(dir / "a" / "b" / "file.txt"));
  }
  // THEN at the end of its scope all of it is gone
  EXPECT_FALSE(fs::exists(where)) << where;
}

TEST(ScratchDir, NoTwoShareADirectoryAndASocketPathInOneFits) {
  // GIVEN two scratch directories alive at once, of one prefix
  const ScratchDir a("divsd-test-sigkill-replay");
  const ScratchDir b("divsd-test-sigkill-replay");
  // THEN they differ, and divsd's control socket in either stays within a Unix socket's 107
  // bytes (test names are long: a directory named after one was not)
  EXPECT_NE(a.path(), b.path());
  EXPECT_LE((a / "divsd.sock").string().size(), 107U) << a.path();
}

}  // namespace
}  // namespace divsnav::test
