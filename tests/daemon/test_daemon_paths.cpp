#include <gtest/gtest.h>

#include <cstring>

#include "divsnav/daemon/daemon_paths.h"

namespace divsnav::daemon {
namespace {

const char* noEnvironment(const char*) {
  return nullptr;
}

const char* systemdEnvironment(const char* name) {
  if (std::strcmp(name, "STATE_DIRECTORY") == 0) {
    return "/var/lib/divsd:/var/lib/other";
  }
  if (std::strcmp(name, "RUNTIME_DIRECTORY") == 0) {
    return "/run/divsd";
  }
  if (std::strcmp(name, "LOGS_DIRECTORY") == 0) {
    return "";  // set but empty: as if unset
  }
  return nullptr;
}

TEST(DaemonPaths, DefaultsWithoutOptionsOrEnvironment) {
  const DaemonPaths p = resolvePaths({}, noEnvironment);
  EXPECT_EQ(p.state_dir, "/var/lib/divsd");
  EXPECT_EQ(p.runtime_dir, "/run/divsd");
  EXPECT_EQ(p.logs_dir, "/var/log/divsd");
  EXPECT_EQ(p.socket(), "/run/divsd/divsd.sock");
  EXPECT_EQ(p.routeFile("hall"), "/var/lib/divsd/routes/hall.divsroute");
}

TEST(DaemonPaths, SystemdDirectoriesTakeTheFirstOfTheList) {
  const DaemonPaths p = resolvePaths({}, systemdEnvironment);
  EXPECT_EQ(p.state_dir, "/var/lib/divsd");
  EXPECT_EQ(p.runtime_dir, "/run/divsd");
  EXPECT_EQ(p.logs_dir, "/var/log/divsd");
}

TEST(DaemonPaths, OptionsWinOverTheEnvironment) {
  const DaemonPaths p = resolvePaths({"/tmp/s", "/tmp/r", "/tmp/l"}, systemdEnvironment);
  EXPECT_EQ(p.state_dir, "/tmp/s");
  EXPECT_EQ(p.runtime_dir, "/tmp/r");
  EXPECT_EQ(p.logs_dir, "/tmp/l");
  EXPECT_EQ(p.routesDir(), "/tmp/s/routes");
}

TEST(DaemonPaths, RouteNamesNeverLeaveTheRoutesDirectory) {
  EXPECT_FALSE(routeNameError("corridor-2_B"));
  EXPECT_FALSE(routeNameError(std::string(64, 'a')));
  for (const char* bad :
       {"", "../etc/passwd", "a/b", ".hidden", "a.b", "latest", "with space", "é"}) {
    EXPECT_TRUE(routeNameError(bad)) << bad;
  }
  EXPECT_TRUE(routeNameError(std::string(65, 'a')));
  EXPECT_TRUE(routeNameError(std::string_view("a\0b", 3)));
}

}  // namespace
}  // namespace divsnav::daemon
