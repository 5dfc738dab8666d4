// Kernel tests (run in the qemu guest, label "kernel"): the status LED against the real
// gpio-sim driver. The level the backend drives is read back through gpio-sim's sysfs value
// file, as a meter on the LED's pin would. Also: the teach button found by chip + offset.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "allocation_counter.h"
#include "divsnav/hardware/gpio_button.h"
#include "divsnav/hardware/led_pattern.h"
#include "divsnav/hardware/status_led.h"

namespace divsnav::hw {
namespace {

using std::chrono::milliseconds;
constexpr std::int64_t kMs = 1'000'000;
constexpr unsigned kLedOffset = 5;     // tests/kernel/vminit names gpio-sim line 5 "status_led"
constexpr unsigned kButtonOffset = 3;  // ... and line 3 "teach_button"
constexpr unsigned kSpareOffset = 6;   // an unnamed line
constexpr const char* kSimConfig = "/sys/kernel/config/gpio-sim/divsnav";

std::int64_t nowNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string readLine(const std::string& path) {
  char buf[128] = {};
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0)
    return {};
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  std::string s(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' '))
    s.pop_back();
  return s;
}

bool writeFile(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY);
  if (fd < 0)
    return false;
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  ::close(fd);
  return ok;
}

class SimLed : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_NE(std::getenv("DIVSNAV_GPIOSIM_SYSFS"), nullptr)
        << "DIVSNAV_GPIOSIM_SYSFS not set: not in the kernel-test guest?";
    findSim();
  }
  void TearDown() override {
    if (sampler_.joinable())
      sampler_.join();
    by_name_.cleanup();
    setPull(kButtonOffset, false);
  }
  // The sim's sysfs directory and chip name, from its configfs entry (the chip may have been
  // recreated).
  void findSim() {
    const std::string dev = readLine(std::string(kSimConfig) + "/dev_name");
    chip_name_ = readLine(std::string(kSimConfig) + "/bank0/chip_name");
    sysfs_ = "/sys/devices/platform/" + dev + "/" + chip_name_;
    ASSERT_EQ(::access(valuePath(kLedOffset).c_str(), R_OK), 0) << valuePath(kLedOffset);
  }
  static void setLive(bool live) {
    ASSERT_TRUE(writeFile(std::string(kSimConfig) + "/live", live ? "1" : "0"));
  }
  [[nodiscard]] std::string valuePath(unsigned offset) const {
    return sysfs_ + "/sim_gpio" + std::to_string(offset) + "/value";
  }
  /// The line's physical level as gpio-sim holds it: 0, 1, or -1 when unreadable.
  [[nodiscard]] int value(unsigned offset = kLedOffset) const {
    const std::string v = readLine(valuePath(offset));
    return v == "1" ? 1 : (v == "0" ? 0 : -1);
  }
  void setPull(unsigned offset, bool high) const {
    if (sysfs_.empty())
      return;
    EXPECT_TRUE(writeFile(sysfs_ + "/sim_gpio" + std::to_string(offset) + "/pull",
                          high ? "pull-up" : "pull-down"));
  }

  std::string chip_name_;  ///< e.g. "gpiochip0"
  std::string sysfs_;      ///< holds sim_gpioN/{value,pull}
  StatusLed by_name_{StatusLedConfig{.line_name = "status_led"}};
  std::thread sampler_;
};

TEST_F(SimLed, ByNameDrivesTheLineOnAndOff) {
  // GIVEN the LED found by its line name
  ASSERT_EQ(by_name_.configure(), Status::kOk) << by_name_.lastError();
  EXPECT_EQ(by_name_.chipName(), chip_name_);
  EXPECT_EQ(by_name_.lineOffset(), kLedOffset);
  // WHEN activated THEN the line is an output driven low (off), even with a pull-up
  setPull(kLedOffset, true);
  ASSERT_EQ(by_name_.activate(), Status::kOk) << by_name_.lastError();
  EXPECT_EQ(by_name_.lifecycle(), Lifecycle::kActive);
  EXPECT_EQ(value(), 0);
  // WHEN lit and darkened THEN the line follows, and write() allocates nothing
  const std::uint64_t before = test::threadAllocations();
  const Status on = by_name_.write(true);
  const std::uint64_t during = test::threadAllocations();
  const int level_on = value();
  const std::uint64_t read_back = test::threadAllocations();
  const Status off = by_name_.write(false);
  const std::uint64_t after = test::threadAllocations();
  EXPECT_EQ(on, Status::kOk) << by_name_.lastError();
  EXPECT_EQ(level_on, 1);
  EXPECT_EQ(off, Status::kOk) << by_name_.lastError();
  EXPECT_EQ(value(), 0);
  EXPECT_EQ(during - before, 0u) << "write(true) allocated";
  EXPECT_EQ(after - read_back, 0u) << "write(false) allocated";
  // WHEN lit and then deactivated THEN dark and released. (deactivate() drives the line off
  // before releasing it, for real chips that keep a released output's level; gpio-sim shows a
  // released line's pull instead, so that step is not visible here.)
  ASSERT_EQ(by_name_.write(true), Status::kOk);
  EXPECT_TRUE(by_name_.lit());
  setPull(kLedOffset, false);
  EXPECT_EQ(by_name_.deactivate(), Status::kOk) << by_name_.lastError();
  EXPECT_FALSE(by_name_.lit());
  EXPECT_EQ(value(), 0);
  // AND write() is refused while inactive
  EXPECT_EQ(by_name_.write(true), Status::kError);
  EXPECT_EQ(value(), 0);
}

TEST_F(SimLed, ActiveLowLightsAtZeroByChipPathAndOffset) {
  // GIVEN an active-low LED on line 5 given as /dev/gpiochipN + offset (the chip as it is
  // now: an earlier test may have recreated it, leaving DIVSNAV_GPIOSIM_CHIP stale)
  StatusLed led({.line_name = "",
                 .chip = "/dev/" + chip_name_,
                 .line_offset = kLedOffset,
                 .active_low = true});
  ASSERT_EQ(led.configure(), Status::kOk) << led.lastError();
  EXPECT_EQ(led.chipName(), chip_name_);
  EXPECT_EQ(led.lineOffset(), kLedOffset);
  // WHEN activated THEN off is a high line
  ASSERT_EQ(led.activate(), Status::kOk) << led.lastError();
  EXPECT_EQ(value(), 1);
  // WHEN lit THEN low; darkened THEN high
  ASSERT_EQ(led.write(true), Status::kOk) << led.lastError();
  EXPECT_EQ(value(), 0);
  ASSERT_EQ(led.write(false), Status::kOk) << led.lastError();
  EXPECT_EQ(value(), 1);
  // WHEN lit and deactivated THEN released: the line reads its pull-up (dark) again
  setPull(kLedOffset, true);
  ASSERT_EQ(led.write(true), Status::kOk);
  EXPECT_EQ(led.deactivate(), Status::kOk) << led.lastError();
  EXPECT_EQ(value(), 1);
  led.cleanup();
  setPull(kLedOffset, false);
}

TEST_F(SimLed, ByChipNameAndOffsetOnAnUnnamedLine) {
  // GIVEN an LED on unnamed line 6, the chip given by name (gpiochipN)
  StatusLed led({.line_name = "", .chip = chip_name_, .line_offset = kSpareOffset});
  ASSERT_EQ(led.configure(), Status::kOk) << led.lastError();
  EXPECT_EQ(led.lineOffset(), kSpareOffset);
  ASSERT_EQ(led.activate(), Status::kOk) << led.lastError();
  // WHEN lit THEN that line, and only that one, is high
  ASSERT_EQ(led.write(true), Status::kOk) << led.lastError();
  EXPECT_EQ(value(kSpareOffset), 1);
  EXPECT_EQ(value(kLedOffset), 0);
  ASSERT_EQ(led.write(false), Status::kOk);
  EXPECT_EQ(value(kSpareOffset), 0);
}

TEST_F(SimLed, FastBlinkDrivenByAThreadForOneSecond) {
  // GIVEN the LED, active, and a pattern blinking fast at 5 Hz (changes every 100 ms)
  ASSERT_EQ(by_name_.configure(), Status::kOk) << by_name_.lastError();
  ASSERT_EQ(by_name_.activate(), Status::kOk) << by_name_.lastError();
  ASSERT_EQ(value(), 0);
  // WHEN a thread samples the line every 5 ms while this one drives the pattern for 1 s,
  // sleeping (TIMER_ABSTIME) until each nextChangeNs()
  std::atomic<bool> done{false};
  std::vector<int> samples;
  samples.reserve(4096);
  sampler_ = std::thread([&] {
    while (!done.load()) {
      samples.push_back(value());
      std::this_thread::sleep_for(milliseconds(5));
    }
    samples.push_back(value());
  });
  std::this_thread::sleep_for(milliseconds(50));  // the sampler has seen "off"
  LedPattern pattern(1.0, 5.0);
  const std::int64_t start = nowNs();
  const std::int64_t end = start + 1000 * kMs;  // changes at +100 … +900 ms: 10 writes
  pattern.set(LedMode::kFastBlink, start);
  int writes = 0;
  std::uint64_t allocations = 0;
  for (std::int64_t now = start; now < end; now = nowNs()) {
    const std::uint64_t before = test::threadAllocations();
    const Status s = by_name_.write(pattern.level(now));
    allocations += test::threadAllocations() - before;
    EXPECT_EQ(s, Status::kOk) << by_name_.lastError();
    if (s != Status::kOk)
      break;
    ++writes;
    const std::int64_t wake = std::min(pattern.nextChangeNs(now), end);
    const timespec ts{static_cast<time_t>(wake / 1'000'000'000),
                      static_cast<long>(wake % 1'000'000'000)};
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  EXPECT_EQ(by_name_.write(false), Status::kOk);
  std::this_thread::sleep_for(milliseconds(50));
  done = true;
  sampler_.join();
  // THEN the line made about 10 transitions (off→on at the start, then every 100 ms) and
  // ended off; a guest stall may hide a change from the sampler, never add one
  int transitions = 0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    ASSERT_GE(samples[i], 0) << "value file unreadable";
    transitions += samples[i] != samples[i - 1] ? 1 : 0;
  }
  EXPECT_GE(writes, 9);
  EXPECT_LE(writes, 12);
  EXPECT_GE(transitions, 6) << samples.size() << " samples";
  EXPECT_LE(transitions, 10);
  EXPECT_EQ(samples.front(), 0);
  EXPECT_EQ(samples.back(), 0);
  // AND the driving loop's writes allocated nothing
  EXPECT_EQ(allocations, 0u);
}

TEST_F(SimLed, MissingLineIsAClearError) {
  // GIVEN a line name no chip has THEN configure fails, naming it
  StatusLed led({.line_name = "no_such_led"});
  EXPECT_EQ(led.configure(), Status::kError);
  EXPECT_NE(led.lastError().find("no_such_led"), std::string::npos) << led.lastError();
  EXPECT_NE(led.lastError().find("no GPIO chip"), std::string::npos) << led.lastError();
  EXPECT_EQ(led.activate(), Status::kError);
  EXPECT_EQ(led.write(true), Status::kError);
  // GIVEN an offset past the chip's 8 lines THEN configure fails, saying how many it has
  StatusLed past({.line_name = "", .chip = chip_name_, .line_offset = 99});
  EXPECT_EQ(past.configure(), Status::kError);
  EXPECT_NE(past.lastError().find("only 8 lines"), std::string::npos) << past.lastError();
  // GIVEN a chip that does not exist THEN configure fails, naming it
  StatusLed nochip({.line_name = "", .chip = "/dev/gpiochip99", .line_offset = 0});
  EXPECT_EQ(nochip.configure(), Status::kError);
  EXPECT_NE(nochip.lastError().find("gpiochip99"), std::string::npos) << nochip.lastError();
  // GIVEN neither name nor chip THEN an error, not a search for ""
  StatusLed none({.line_name = ""});
  EXPECT_EQ(none.configure(), Status::kError);
}

TEST_F(SimLed, DeactivateReleasesTheLine) {
  // GIVEN the LED active on line 5
  ASSERT_EQ(by_name_.configure(), Status::kOk) << by_name_.lastError();
  ASSERT_EQ(by_name_.activate(), Status::kOk) << by_name_.lastError();
  // WHEN a second consumer asks for the line THEN refused, saying who holds it
  StatusLed other(
      {.line_name = "", .chip = chip_name_, .line_offset = kLedOffset, .consumer = "second"});
  ASSERT_EQ(other.configure(), Status::kOk) << other.lastError();
  EXPECT_EQ(other.activate(), Status::kError);
  EXPECT_NE(other.lastError().find("held by 'divsd'"), std::string::npos) << other.lastError();
  GpioButton input({.line_name = "status_led", .chip = "", .line_offset = 0});
  ASSERT_EQ(input.configure(), Status::kOk) << input.lastError();
  EXPECT_EQ(input.activate(), Status::kError);
  // WHEN the LED is deactivated THEN the line is free: the second request succeeds and drives
  ASSERT_EQ(by_name_.deactivate(), Status::kOk) << by_name_.lastError();
  ASSERT_EQ(other.activate(), Status::kOk) << other.lastError();
  ASSERT_EQ(other.write(true), Status::kOk) << other.lastError();
  EXPECT_EQ(value(), 1);
  ASSERT_EQ(other.deactivate(), Status::kOk);
  // AND so does an input request (the button backend's)
  EXPECT_EQ(input.activate(), Status::kOk) << input.lastError();
  input.cleanup();
  // AND the first LED can take it back
  EXPECT_EQ(by_name_.activate(), Status::kOk) << by_name_.lastError();
}

TEST_F(SimLed, ChipRemovalGivesDisconnectedAndReconfigureRecovers) {
  // GIVEN the LED active
  ASSERT_EQ(by_name_.configure(), Status::kOk) << by_name_.lastError();
  ASSERT_EQ(by_name_.activate(), Status::kOk) << by_name_.lastError();
  // WHEN the chip goes away (gpio-sim device taken down) THEN write() reports kDisconnected
  setLive(false);
  EXPECT_EQ(by_name_.write(true), Status::kDisconnected) << by_name_.lastError();
  // AND deactivate still releases (and says the chip is gone)
  EXPECT_EQ(by_name_.deactivate(), Status::kDisconnected);
  EXPECT_EQ(by_name_.lifecycle(), Lifecycle::kInactive);
  // WHEN it comes back THEN cleanup + configure + activate drive it again
  by_name_.cleanup();
  setLive(true);
  findSim();
  ASSERT_EQ(by_name_.configure(), Status::kOk) << by_name_.lastError();
  ASSERT_EQ(by_name_.activate(), Status::kOk) << by_name_.lastError();
  ASSERT_EQ(by_name_.write(true), Status::kOk) << by_name_.lastError();
  EXPECT_EQ(value(), 1);
}

TEST_F(SimLed, ButtonFoundByChipAndOffsetReadsAPress) {
  // GIVEN the teach button given as /dev/gpiochipN + offset 3 (no name), active high
  setPull(kButtonOffset, false);
  GpioButton button({.line_name = "",
                     .chip = "/dev/" + chip_name_,
                     .line_offset = kButtonOffset,
                     .debounce = {.settle_ns = 80 * kMs, .long_press_ns = 800 * kMs}});
  ASSERT_EQ(button.configure(), Status::kOk) << button.lastError();
  EXPECT_EQ(button.chipName(), chip_name_);
  EXPECT_EQ(button.lineOffset(), kButtonOffset);
  ASSERT_EQ(button.activate(), Status::kOk) << button.lastError();
  // WHEN pressed for 250 ms through the sim's pull (a second thread)
  std::int64_t press_from = 0, press_to = 0, release_from = 0, release_to = 0;
  sampler_ = std::thread([&] {
    press_from = nowNs();
    setPull(kButtonOffset, true);
    press_to = nowNs();
    std::this_thread::sleep_for(milliseconds(250));
    release_from = nowNs();
    setPull(kButtonOffset, false);
    release_to = nowNs();
  });
  ButtonEvent e{};
  const Status s = button.read(e, 3000);
  sampler_.join();
  // THEN one press, as long as the hold (50 ms slack: gpio-sim's irq_work under TCG), short
  // unless a guest stall stretched the hold past the long-press time
  ASSERT_EQ(s, Status::kOk) << button.lastError();
  EXPECT_GE(e.duration_ns, release_from - press_to - 50 * kMs);
  EXPECT_LE(e.duration_ns, release_to - press_from + 50 * kMs);
  if (release_to - press_from + 50 * kMs < 800 * kMs) {
    EXPECT_EQ(e.press, ButtonPress::kShort);
  }
  EXPECT_GE(e.timestamp_ns, press_from - 50 * kMs);
  // AND nothing more
  EXPECT_EQ(button.read(e, 500), Status::kTimeout);
}

}  // namespace
}  // namespace divsnav::hw
