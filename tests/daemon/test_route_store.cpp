#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "divsnav/daemon/route_store.h"
#include "route_test_util.h"
#include "scratch_dir.h"

namespace divsnav::daemon {
namespace {
namespace fs = std::filesystem;

using test::makeMeta;
using test::makeRoute;
using test::readBytes;
using test::routeParams;
using test::writeBytes;

constexpr std::int64_t kSecondNs = 1'000'000'000;
constexpr std::int64_t kCreated = 1'797'544'200 * kSecondNs;  // 2026-12-17T21:50:00Z

/// A fresh directory under the system's temporary directory (a ScratchDir), the routes
/// directory inside it.
class RouteStoreTest : public ::testing::Test {
 protected:
  /// Every file in the routes directory with its bytes.
  std::map<std::string, std::vector<std::uint8_t>> snapshot() const {
    std::map<std::string, std::vector<std::uint8_t>> files;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      files[entry.path().filename().string()] =
          entry.is_symlink() ? std::vector<std::uint8_t>{} : readBytes(entry.path());
    }
    return files;
  }

  divsnav::test::ScratchDir base_{"divsnav-routes"};
  fs::path dir_ = base_ / "state" / "routes";
};

TEST_F(RouteStoreTest, OpenCreatesTheDirectoryWithMode0750) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  struct stat st {};
  ASSERT_EQ(::stat(dir_.c_str(), &st), 0);
  EXPECT_TRUE(S_ISDIR(st.st_mode));
  EXPECT_EQ(st.st_mode & 07777, 0750u);
  // AND opening again is fine, a file in the way is an error
  EXPECT_EQ(store.open(), std::nullopt);
  writeBytes(base_ / "plain", {1, 2, 3});
  RouteStore blocked(base_ / "plain" / "routes");
  const auto error = blocked.open();
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("is not a directory"), std::string::npos) << *error;
}

TEST_F(RouteStoreTest, SaveListShowLoadDelete) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  EXPECT_TRUE(store.list().empty());
  // GIVEN two saved routes
  const nav::Route a = makeRoute(200, 1);
  const nav::Route b = makeRoute(70, 2);
  ASSERT_EQ(store.save("corridor", a, makeMeta(routeParams(), kCreated, true)), std::nullopt);
  ASSERT_EQ(store.save("lab_loop-2", b, makeMeta(routeParams(), kCreated + kSecondNs, false)),
            std::nullopt);
  // THEN both are listed, by name, with their length, frames, time and completeness
  std::vector<std::string> problems;
  const std::vector<RouteInfo> routes = store.list(&problems);
  EXPECT_TRUE(problems.empty());
  ASSERT_EQ(routes.size(), 2u);
  EXPECT_EQ(routes[0].name, "corridor");
  EXPECT_EQ(routes[0].frames, 200u);
  EXPECT_DOUBLE_EQ(routes[0].length_m, a.length_m());
  EXPECT_EQ(routes[0].created_unix_ns, kCreated);
  EXPECT_EQ(routes[0].created_iso, "2026-12-17T21:50:00Z");
  EXPECT_TRUE(routes[0].complete);
  EXPECT_FALSE(routes[0].damaged);
  EXPECT_EQ(routes[1].name, "lab_loop-2");
  EXPECT_EQ(routes[1].created_iso, "2026-12-17T21:50:01Z");
  EXPECT_FALSE(routes[1].complete);
  // AND files have mode 0640, no temporary file is left
  struct stat st {};
  ASSERT_EQ(::stat(store.pathOf("corridor").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  EXPECT_EQ(snapshot().size(), 2u);
  // AND show and load give the same route back
  std::string error;
  const auto info = store.info("corridor", &error);
  ASSERT_TRUE(info) << error;
  EXPECT_EQ(info->frames, 200u);
  const auto loaded = store.load("corridor", &error);
  ASSERT_TRUE(loaded) << error;
  EXPECT_TRUE(test::samePrefix(a, loaded->route, 200));
  // WHEN one is deleted THEN it is gone and deleting it again is refused
  ASSERT_TRUE(store.remove("corridor", &error)) << error;
  EXPECT_FALSE(store.load("corridor", &error));
  EXPECT_EQ(error, "no route named 'corridor'");
  EXPECT_FALSE(store.remove("corridor", &error));
  EXPECT_EQ(error, "no route named 'corridor'");
  ASSERT_EQ(store.list().size(), 1u);
  EXPECT_EQ(store.list()[0].name, "lab_loop-2");
}

TEST_F(RouteStoreTest, LatestIsTheNewestLoadableRoute) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  std::string error;
  EXPECT_FALSE(store.load("latest", &error));
  EXPECT_EQ(error, "no route is stored");
  // GIVEN routes created at t, t+2 s (incomplete) and t−5 s, and a damaged one at t+9 s
  ASSERT_EQ(store.save("b", makeRoute(10, 1), makeMeta(routeParams(), kCreated)), std::nullopt);
  ASSERT_EQ(
      store.save("a", makeRoute(11, 2), makeMeta(routeParams(), kCreated + 2 * kSecondNs, false)),
      std::nullopt);
  ASSERT_EQ(store.save("z", makeRoute(12, 3), makeMeta(routeParams(), kCreated - 5 * kSecondNs)),
            std::nullopt);
  ASSERT_EQ(store.save("d", makeRoute(13, 4), makeMeta(routeParams(), kCreated + 9 * kSecondNs)),
            std::nullopt);
  std::vector<std::uint8_t> bytes = readBytes(store.pathOf("d"));
  bytes[bytes.size() - 10] ^= 1;
  writeBytes(store.pathOf("d"), bytes);
  // WHEN "latest" is loaded THEN it is "a" (newest loadable, complete or not)
  const auto latest = store.load("latest", &error);
  ASSERT_TRUE(latest) << error;
  EXPECT_EQ(latest->route.profileSize(), 11u);
  EXPECT_FALSE(latest->meta.complete);
  // AND with every route damaged, "latest" says so
  for (const char* name : {"a", "b", "z"}) {
    ASSERT_TRUE(store.remove(name, &error)) << error;
  }
  EXPECT_FALSE(store.load("latest", &error));
  EXPECT_NE(error.find("no loadable route"), std::string::npos) << error;
}

TEST_F(RouteStoreTest, BadNamesAreRefusedAndNothingLeavesTheDirectory) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  const nav::Route route = makeRoute(10);
  const std::string long_name(65, 'a');
  for (const std::string name : {"../x", "", "a.b", "latest", "a/b", "/etc/passwd", ".", "..",
                                 "x y", "ñ", long_name.c_str()}) {
    std::string error;
    EXPECT_TRUE(store.save(name, route, makeMeta())) << name;
    EXPECT_FALSE(store.remove(name, &error)) << name;
    EXPECT_FALSE(error.empty());
    if (name != "latest") {
      EXPECT_FALSE(store.load(name, &error)) << name;
      EXPECT_FALSE(error.empty());
    }
    EXPECT_FALSE(store.info(name, &error)) << name;
    EXPECT_FALSE(store.exists(name));
  }
  // A name of 64 characters is fine.
  EXPECT_EQ(store.save(std::string(64, 'a'), route, makeMeta()), std::nullopt);
  // Nothing was written outside the routes directory, nothing else inside.
  EXPECT_EQ(snapshot().size(), 1u);
  std::size_t outside = 0;
  for (const auto& entry : fs::recursive_directory_iterator(base_)) {
    outside += entry.path().parent_path() != dir_ && entry.is_regular_file() ? 1 : 0;
  }
  EXPECT_EQ(outside, 0u);
}

TEST_F(RouteStoreTest, DamagedFilesAreRefusedAndLeftByteIdentical) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  // GIVEN a route of 150 frames (3 blocks) and a good one beside it
  ASSERT_EQ(store.save("good", makeRoute(20, 8), makeMeta()), std::nullopt);
  ASSERT_EQ(store.save("victim", makeRoute(150, 9), makeMeta()), std::nullopt);
  const std::vector<std::uint8_t> original = readBytes(store.pathOf("victim"));
  // WHEN one byte in the header or in any block is changed on disk
  const std::size_t record = routeRecordBytes(50, 32);
  const std::size_t header = original.size() - 150 * record - 3 * 12;
  const std::vector<std::size_t> positions = {
      20, header - 2, header + 3, header + 64 * record, header + 130 * record, original.size() - 1};
  for (const std::size_t at : positions) {
    std::vector<std::uint8_t> damaged = original;
    damaged[at] ^= 0x10;
    writeBytes(store.pathOf("victim"), damaged);
    // THEN load refuses it with one sentence naming the route and the damage
    std::string error;
    EXPECT_FALSE(store.load("victim", &error)) << at;
    EXPECT_NE(error.find("route 'victim'"), std::string::npos) << error;
    EXPECT_NE(error.find("damaged"), std::string::npos) << error;
    // AND list does not show it but reports it, and the good route is still listed
    std::vector<std::string> problems;
    const auto routes = store.list(&problems);
    ASSERT_EQ(routes.size(), 1u);
    EXPECT_EQ(routes[0].name, "good");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], error);
    // AND the file is left in place byte-identical
    EXPECT_EQ(readBytes(store.pathOf("victim")), damaged) << at;
  }
  // Truncated at many lengths: refused and left in place.
  for (std::size_t n = 0; n < original.size(); n += 97) {
    const std::vector<std::uint8_t> prefix(original.begin(),
                                           original.begin() + static_cast<std::ptrdiff_t>(n));
    writeBytes(store.pathOf("victim"), prefix);
    std::string error;
    EXPECT_FALSE(store.load("victim", &error)) << n;
    EXPECT_NE(error.find("cannot be loaded"), std::string::npos) << error;
    EXPECT_EQ(store.list().size(), 1u);
    EXPECT_EQ(readBytes(store.pathOf("victim")), prefix);
  }
  // A newer format version: refused by number.
  std::vector<std::uint8_t> newer = original;
  newer[8] = 2;
  resealRouteImage(newer);
  writeBytes(store.pathOf("victim"), newer);
  std::string error;
  EXPECT_FALSE(store.load("victim", &error));
  EXPECT_NE(error.find("format version 2, this divsd reads 1"), std::string::npos) << error;
  // And the damaged file can still be deleted.
  EXPECT_TRUE(store.remove("victim", &error)) << error;
}

TEST_F(RouteStoreTest, SymbolicLinksAreRefused) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  // GIVEN a valid route file outside the directory and a link to it named like a route
  const fs::path outside = base_ / "elsewhere.divsroute";
  writeBytes(outside, encodeRoute(makeRoute(10), makeMeta()));
  fs::create_symlink(outside, store.pathOf("evil"));
  // THEN load, list and delete refuse it, and the target is untouched
  std::string error;
  EXPECT_FALSE(store.load("evil", &error));
  EXPECT_NE(error.find("symbolic link"), std::string::npos) << error;
  std::vector<std::string> problems;
  EXPECT_TRUE(store.list(&problems).empty());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("symbolic link"), std::string::npos);
  EXPECT_FALSE(store.remove("evil", &error));
  EXPECT_NE(error.find("symbolic link"), std::string::npos) << error;
  EXPECT_TRUE(fs::is_symlink(store.pathOf("evil")));
  // AND a new teach may not take its name
  RouteCheckpointWriter writer(store, 100);
  EXPECT_TRUE(writer.begin("evil", routeParams(), makeMeta()));
  // AND a directory named like a route is refused too
  fs::create_directory(store.pathOf("folder"));
  EXPECT_FALSE(store.load("folder", &error));
  EXPECT_NE(error.find("not a regular file"), std::string::npos) << error;
}

TEST_F(RouteStoreTest, TemporaryAndForeignFilesDoNotConfuseList) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  ASSERT_EQ(store.save("kept", makeRoute(10), makeMeta()), std::nullopt);
  // GIVEN the leftovers of an interrupted save and unrelated files
  writeBytes(dir_ / "kept.divsroute.tmp-abc123", {1, 2, 3});
  writeBytes(dir_ / "other.divsroute.tmp-XYZ999", encodeRoute(makeRoute(5), makeMeta()));
  writeBytes(dir_ / "notes.txt", {'h', 'i'});
  writeBytes(dir_ / "a.b.divsroute", encodeRoute(makeRoute(5), makeMeta()));
  // THEN list shows the route, ignores the temporaries and reports the bad name
  std::vector<std::string> problems;
  const auto routes = store.list(&problems);
  ASSERT_EQ(routes.size(), 1u);
  EXPECT_EQ(routes[0].name, "kept");
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("a.b.divsroute"), std::string::npos);
  // AND removeLeftovers() removes the two temporaries only
  EXPECT_EQ(store.removeLeftovers(), 2u);
  EXPECT_EQ(snapshot().size(), 3u);
}

TEST_F(RouteStoreTest, CreateOnlyNeverOverwrites) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  ASSERT_EQ(store.save("one", makeRoute(10, 1), makeMeta()), std::nullopt);
  const auto before = readBytes(store.pathOf("one"));
  const auto error = store.save("one", makeRoute(12, 2), makeMeta(), SaveMode::kCreateOnly);
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("exists"), std::string::npos) << *error;
  EXPECT_EQ(readBytes(store.pathOf("one")), before);
  EXPECT_EQ(snapshot().size(), 1u);
  // An unwritable route is refused before anything is written.
  nav::Route empty;
  empty.reserve(1, 50, 32);
  empty.setParams(routeParams());
  EXPECT_TRUE(store.save("two", empty, makeMeta()));
  EXPECT_FALSE(store.exists("two"));
}

TEST_F(RouteStoreTest, CheckpointWriterSavesIncompleteThenComplete) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  const nav::Route source = makeRoute(300, 4);  // about 4.6 m
  RouteCheckpointWriter writer(store, 1000, 1.0);
  ASSERT_EQ(writer.begin("taught", routeParams(), makeMeta(routeParams(), 0)), std::nullopt);
  EXPECT_TRUE(writer.teaching());
  EXPECT_EQ(writer.name(), "taught");
  // A second teach, or one of an existing name, is refused.
  EXPECT_TRUE(writer.begin("other", routeParams(), makeMeta()));
  RouteCheckpointWriter second(store, 10);
  ASSERT_EQ(store.save("exists", makeRoute(5), makeMeta()), std::nullopt);
  EXPECT_TRUE(second.begin("exists", routeParams(), makeMeta()));
  EXPECT_TRUE(second.begin("bad.name", routeParams(), makeMeta()));
  EXPECT_TRUE(second.begin("wide", routeParams(nav::kMaxRecordBins + 2, 32), makeMeta()));
  // WHEN frames are added and checkpoints taken when due
  int checkpoints = 0;
  for (std::size_t i = 0; i < 200; ++i) {
    ASSERT_TRUE(writer.add(source.record(i)));
    if (writer.checkpointDue(source.record(i).distance_m)) {
      ASSERT_EQ(writer.checkpoint(), std::nullopt);
      ++checkpoints;
      // THEN each checkpoint is a loadable, incomplete prefix of the route
      std::string error;
      const auto loaded = store.load("taught", &error);
      ASSERT_TRUE(loaded) << error;
      EXPECT_FALSE(loaded->meta.complete);
      EXPECT_TRUE(test::samePrefix(source, loaded->route, i + 1));
      EXPECT_GT(loaded->meta.created_unix_ns, kCreated - 365 * 24 * 3600 * kSecondNs);
    }
  }
  // One per metre: at 1 m, 2 m, … up to the last frame's distance (about 3.1 m).
  EXPECT_EQ(checkpoints, static_cast<int>(source.record(199).distance_m));
  EXPECT_GE(checkpoints, 2);
  EXPECT_FALSE(writer.checkpointDue());
  EXPECT_EQ(writer.checkpoint(), std::nullopt);  // a third one, not due, is allowed
  // WHEN the teach ends THEN the route is complete with all its frames
  ASSERT_EQ(writer.finish(), std::nullopt);
  EXPECT_FALSE(writer.teaching());
  std::string error;
  const auto loaded = store.load("taught", &error);
  ASSERT_TRUE(loaded) << error;
  EXPECT_TRUE(loaded->meta.complete);
  EXPECT_TRUE(test::samePrefix(source, loaded->route, 200));
  EXPECT_FALSE(writer.add(source.record(200)));  // not teaching
  EXPECT_TRUE(writer.checkpoint());
  // AND a teach without frames saves nothing; an abandoned one keeps its last checkpoint
  ASSERT_EQ(writer.begin("empty", routeParams(), makeMeta()), std::nullopt);
  EXPECT_TRUE(writer.finish());
  EXPECT_FALSE(store.exists("empty"));
  ASSERT_EQ(writer.begin("abandoned", routeParams(), makeMeta()), std::nullopt);
  for (std::size_t i = 0; i < 100; ++i) {
    ASSERT_TRUE(writer.add(source.record(i)));
  }
  ASSERT_EQ(writer.checkpoint(), std::nullopt);
  ASSERT_TRUE(writer.add(source.record(100)));
  writer.abandon();
  const auto abandoned = store.load("abandoned", &error);
  ASSERT_TRUE(abandoned) << error;
  EXPECT_FALSE(abandoned->meta.complete);
  EXPECT_EQ(abandoned->route.profileSize(), 100u);
  // AND a full route refuses more frames
  RouteCheckpointWriter small(store, 3);
  ASSERT_EQ(small.begin("small", routeParams(), makeMeta()), std::nullopt);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(small.add(source.record(i)));
  }
  EXPECT_FALSE(small.add(source.record(3)));
  EXPECT_EQ(small.finish(), std::nullopt);
}

/// The child of the SIGKILL test: teaches \a source as route \a name with a checkpoint every
/// 5 cm, then keeps rewriting checkpoints, until it is killed.
[[noreturn]] void teachUntilKilled(const fs::path& dir, const std::string& name,
                                   const nav::Route& source) {
  RouteStore store(dir);
  RouteCheckpointWriter writer(store, source.profileSize(), 0.05);
  if (writer.begin(name, source.params(), makeMeta(source.params(), 0))) {
    std::_Exit(3);
  }
  for (std::size_t i = 0;; i = (i + 1) % source.profileSize()) {
    if (writer.teaching() && writer.route().profileSize() < source.profileSize()) {
      if (!writer.add(source.record(i))) {
        std::_Exit(4);
      }
      if (writer.checkpointDue() && writer.checkpoint()) {
        std::_Exit(5);
      }
    } else if (writer.teaching()) {
      if (writer.finish()) {  // the whole route taught: a complete route
        std::_Exit(6);
      }
    } else {
      ::pause();
    }
  }
}

TEST_F(RouteStoreTest, SigkillNeverDamagesRoutesAndLeavesAPrefix) {
  RouteStore store(dir_);
  ASSERT_EQ(store.open(), std::nullopt);
  ASSERT_EQ(store.save("earlier", makeRoute(120, 5), makeMeta()), std::nullopt);
  std::mt19937 rng(20261217);
  std::map<std::string, std::vector<std::uint8_t>> kept = snapshot();
  int incomplete = 0;
  int absent = 0;
  int mid_write = 0;  // kills that left a temporary file: the kill landed inside a save
  constexpr int kIterations = 12;
  for (int iteration = 0; iteration < kIterations; ++iteration) {
    // GIVEN a child teaching a 600-frame route, checkpointing every 5 cm
    const nav::Route source = makeRoute(600, 100 + static_cast<unsigned>(iteration));
    const std::string name = "interrupted-" + std::to_string(iteration);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      teachUntilKilled(dir_, name, source);
    }
    // WHEN it is SIGKILLed at a random moment
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::uniform_int_distribution<int>(2'000, 80'000)(rng)));
    ASSERT_EQ(::kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child exited with " << WEXITSTATUS(status);
    // THEN every earlier route is byte-identical and still loads
    std::vector<std::string> problems;
    const auto routes = store.list(&problems);
    EXPECT_TRUE(problems.empty()) << problems.front();
    for (const auto& [file, bytes] : kept) {
      ASSERT_EQ(readBytes(dir_ / file), bytes) << file;
    }
    // AND the interrupted route is absent or a loadable prefix of what was taught
    std::string error;
    if (const auto loaded = store.load(name, &error)) {
      const std::size_t frames = loaded->route.profileSize();
      EXPECT_TRUE(test::samePrefix(source, loaded->route, frames)) << name;
      EXPECT_EQ(loaded->meta.complete, frames == source.profileSize());
      incomplete += loaded->meta.complete ? 0 : 1;
      bool listed = false;
      for (const RouteInfo& info : routes) {
        listed = listed || (info.name == name && info.complete == loaded->meta.complete &&
                            info.frames == frames);
      }
      EXPECT_TRUE(listed) << name;
    } else {
      EXPECT_EQ(error, "no route named '" + name + "'");
      ++absent;
    }
    // AND nothing but route files and at most one temporary is in the directory
    std::size_t temporaries = 0;
    for (const auto& [file, bytes] : snapshot()) {
      temporaries += file.find(".divsroute.tmp-") != std::string::npos ? 1 : 0;
    }
    EXPECT_LE(temporaries, 1u);
    mid_write += temporaries > 0 ? 1 : 0;
    store.removeLeftovers();
    kept = snapshot();
  }
  std::printf(
      "SIGKILL x%d: %d interrupted (incomplete), %d before the first checkpoint, %d "
      "inside a save\n",
      kIterations, incomplete, absent, mid_write);
  // Most kills land mid-teach (the seed is fixed; the timing is the machine's).
  EXPECT_GE(incomplete + absent, kIterations / 2);
  EXPECT_GE(incomplete, 1);
}

}  // namespace
}  // namespace divsnav::daemon
