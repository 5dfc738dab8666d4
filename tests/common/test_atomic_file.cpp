// writeFileAtomically and AtomicFileWriter: the target is either wholly old or wholly new, a
// failure says which file and why, and no temporary file is ever left behind.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "divsnav/common/atomic_file.h"
#include "scratch_dir.h"

namespace divsnav::common {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The names in \a dir, sorted.
std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

class AtomicFile : public testing::Test {
 protected:
  // A test that takes the directory's write permission away gives it back before it ends (a
  // failed one keeps the directory, as it is, for a look).
  divsnav::test::ScratchDir dir_{"divsnav-atomic-file"};
};

TEST_F(AtomicFile, WritesTheWholeContent) {
  // GIVEN no file yet
  const fs::path target = dir_ / "route.divsroute";
  // WHEN text and then binary content with NUL bytes are written
  ASSERT_EQ(writeFileAtomically(target, std::string_view("first\n")), std::nullopt);
  EXPECT_EQ(slurp(target), "first\n");
  const std::vector<std::byte> binary = {std::byte{0}, std::byte{1}, std::byte{0xff}, std::byte{0}};
  ASSERT_EQ(writeFileAtomically(target, std::span<const std::byte>(binary)), std::nullopt);
  // THEN the file holds exactly the last content, and nothing else is in the folder
  const std::string content = slurp(target);
  ASSERT_EQ(content.size(), 4U);
  EXPECT_EQ(content[2], '\xff');
  EXPECT_EQ(listing(dir_), std::vector<std::string>{"route.divsroute"});
}

TEST_F(AtomicFile, AnEmptyBufferMakesAnEmptyFile) {
  const fs::path target = dir_ / "empty";
  ASSERT_EQ(writeFileAtomically(target, std::string_view()), std::nullopt);
  EXPECT_TRUE(fs::exists(target));
  EXPECT_EQ(fs::file_size(target), 0U);
}

TEST_F(AtomicFile, AFailedRenameKeepsTheOldTargetAndLeavesNoTemporaryFile) {
  // GIVEN a target that cannot be replaced by a file: a non-empty directory
  const fs::path target = dir_ / "occupied";
  fs::create_directories(target / "inside");
  // WHEN it is written
  const auto error = writeFileAtomically(target, std::string_view("new"));
  // THEN one sentence names the path and the system's reason
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find(target.string()), std::string::npos) << *error;
  EXPECT_NE(error->find("renaming"), std::string::npos) << *error;
  EXPECT_EQ(error->find('\n'), std::string::npos) << *error;
  // AND the target is untouched and no temporary file is left
  EXPECT_TRUE(fs::is_directory(target / "inside"));
  EXPECT_EQ(listing(dir_), std::vector<std::string>{"occupied"});
}

TEST_F(AtomicFile, AMissingDirectoryIsOneClearError) {
  const fs::path target = dir_ / "no" / "such" / "file";
  const auto error = writeFileAtomically(target, std::string_view("x"));
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find(target.string()), std::string::npos) << *error;
  EXPECT_NE(error->find("No such file or directory"), std::string::npos) << *error;
  EXPECT_EQ(listing(dir_), std::vector<std::string>{});
}

TEST_F(AtomicFile, AnUnwritableDirectoryKeepsTheOldContent) {
  // GIVEN an old file in a directory its writer may not write to (the writer runs as an
  // unprivileged user: root may write anywhere, so a root test run drops to "nobody" in a child)
  const fs::path target = dir_ / "config.toml";
  ASSERT_EQ(writeFileAtomically(target, std::string_view("old\n")), std::nullopt);
  fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                            fs::perms::others_read | fs::perms::others_exec);
  fs::permissions(dir_, fs::perms::owner_write, fs::perm_options::remove);
  // WHEN it is replaced
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (::getuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) {
      ::_exit(3);
    }
    const auto error = writeFileAtomically(target, std::string_view("new\n"));
    // THEN it fails, naming the file and the reason
    const bool clear = error && error->find(target.string()) != std::string::npos &&
                       error->find("Permission denied") != std::string::npos;
    ::_exit(!error ? 1 : clear ? 0 : 2);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the write succeeded; 2: unclear error; 3: setuid";
  // AND the old content is intact and nothing else appeared
  fs::permissions(dir_, fs::perms::owner_write, fs::perm_options::add);
  EXPECT_EQ(slurp(target), "old\n");
  EXPECT_EQ(listing(dir_), std::vector<std::string>{"config.toml"});
}

TEST_F(AtomicFile, AStreamingWriterReplacesTheTargetOnlyOnCommit) {
  // GIVEN an old file and a streaming writer for it
  const fs::path target = dir_ / "log.csv";
  ASSERT_EQ(writeFileAtomically(target, std::string_view("old\n")), std::nullopt);
  AtomicFileWriter writer;
  ASSERT_EQ(writer.open(target), std::nullopt);
  EXPECT_TRUE(writer.isOpen());
  // WHEN pieces are appended, THEN the target still has its old content
  ASSERT_EQ(writer.append(std::string_view("a,b\n")), std::nullopt);
  ASSERT_EQ(writer.append(std::string_view("1,2\n")), std::nullopt);
  EXPECT_EQ(slurp(target), "old\n");
  // WHEN committed, THEN it has the new content and the temporary file is gone
  ASSERT_EQ(writer.commit(), std::nullopt);
  EXPECT_FALSE(writer.isOpen());
  EXPECT_EQ(slurp(target), "a,b\n1,2\n");
  EXPECT_EQ(listing(dir_), std::vector<std::string>{"log.csv"});
  // AND a closed writer refuses more work with an error
  EXPECT_TRUE(writer.append(std::string_view("x")).has_value());
  EXPECT_TRUE(writer.commit().has_value());
}

TEST_F(AtomicFile, AnAbandonedWriterLeavesTheTargetAndNoTemporaryFile) {
  // GIVEN an old file
  const fs::path target = dir_ / "route";
  ASSERT_EQ(writeFileAtomically(target, std::string_view("old")), std::nullopt);
  {
    // WHEN a writer appends and is destroyed without commit (a crash of the writing code)
    AtomicFileWriter writer;
    ASSERT_EQ(writer.open(target), std::nullopt);
    ASSERT_EQ(writer.append(std::string_view("half")), std::nullopt);
    EXPECT_EQ(listing(dir_).size(), 2U) << "the temporary file sits next to the target";
    // AND a moved-to writer takes the temporary file with it
    AtomicFileWriter moved = std::move(writer);
    EXPECT_FALSE(writer.isOpen());
    EXPECT_TRUE(moved.isOpen());
  }
  // THEN the target is untouched and the temporary file is gone
  EXPECT_EQ(slurp(target), "old");
  EXPECT_EQ(listing(dir_), std::vector<std::string>{"route"});
}

}  // namespace
}  // namespace divsnav::common
