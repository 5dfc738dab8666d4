// Kernel tests (run in the qemu guest, label "kernel"): the GPIO teach button against the real
// gpio-sim driver. The test drives the line through gpio-sim's sysfs pull file from a second
// thread while the backend reads edges through libgpiod, as a finger on the robot would.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "allocation_counter.h"
#include "divsnav/hardware/gpio_button.h"

namespace divsnav::hw {
namespace {

using std::chrono::milliseconds;
constexpr std::int64_t kMs = 1'000'000;
constexpr int kButtonOffset = 3;  // tests/kernel/vminit names gpio-sim line 3 "teach_button"
constexpr const char* kSimConfig = "/sys/kernel/config/gpio-sim/divsnav";

// Debounce for the tests: 80 ms settle (bounces come ~1 ms apart; TCG on a loaded host may
// stretch that by tens of ms), long press from 800 ms.
constexpr DebounceConfig kDebounce{.settle_ns = 80 * kMs, .long_press_ns = 800 * kMs};

class SimButton : public ::testing::Test {
 protected:
  struct Hold {  ///< steady_clock ns around the first press and the first release edge
    std::int64_t press_from = 0, press_to = 0, release_from = 0, release_to = 0;
    bool distorted = false;  ///< a bounce gap grew past half the settle time
  };
  void SetUp() override {
    ASSERT_NE(std::getenv("DIVSNAV_GPIOSIM_SYSFS"), nullptr)
        << "DIVSNAV_GPIOSIM_SYSFS not set: not in the kernel-test guest?";
    findPullFile();
  }
  // The sim's pull file, from its configfs entry (the chip may have been recreated).
  void findPullFile() {
    const std::string dev = readLine(std::string(kSimConfig) + "/dev_name");
    const std::string chip = readLine(std::string(kSimConfig) + "/bank0/chip_name");
    pull_path_ = "/sys/devices/platform/" + dev + "/" + chip + "/sim_gpio" +
                 std::to_string(kButtonOffset) + "/pull";
    ASSERT_EQ(::access(pull_path_.c_str(), W_OK), 0) << pull_path_;
  }
  static std::string readLine(const std::string& path) {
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
  static void setLive(bool live) {
    const int fd = ::open((std::string(kSimConfig) + "/live").c_str(), O_WRONLY);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::write(fd, live ? "1" : "0", 1), 1);
    ::close(fd);
  }
  void TearDown() override {
    if (driver_.joinable())
      driver_.join();
    if (button_)
      button_->cleanup();
    setLevel(false);
  }
  // Physical line level through the simulator's pull.
  void setLevel(bool high) {
    const int fd = ::open(pull_path_.c_str(), O_WRONLY);
    ASSERT_GE(fd, 0);
    const char* v = high ? "pull-up" : "pull-down";
    ASSERT_GT(::write(fd, v, std::strlen(v)), 0);
    ::close(fd);
  }
  void start(bool active_low) {
    active_low_ = active_low;
    setLevel(active_low);  // released
    button_ = std::make_unique<GpioButton>(GpioButtonConfig{
        .line_name = "teach_button", .active_low = active_low, .debounce = kDebounce});
    ASSERT_EQ(button_->configure(), Status::kOk) << button_->lastError();
    EXPECT_EQ(button_->lineOffset(), static_cast<unsigned>(kButtonOffset));
    ASSERT_EQ(button_->activate(), Status::kOk) << button_->lastError();
  }
  // A press held hold_ms, with `bounces` extra edge pairs 1 ms apart at press and release.
  // Records when the first press edge and the first release edge were made, each bracketed
  // by this thread's clock before and after the write: on a loaded host the guest can stall
  // for hundreds of ms at any point, so only the brackets say what the hold really was.
  static void press(SimButton* self, bool active_low, int hold_ms, int bounces) {
    const bool down = !active_low;
    const auto now = [] { return std::chrono::steady_clock::now().time_since_epoch().count(); };
    Hold& h = self->holds_[self->hold_count_++ % 8];
    h = Hold{};
    // A bounce edge that came more than half the settle time after the previous edge makes
    // a different signal from the one meant: the run is marked distorted (and redone).
    std::int64_t last = 0;
    const auto edge = [&](bool level) {
      const std::int64_t t = now();
      if (last != 0 && t - last > kDebounce.settle_ns / 2)
        h.distorted = true;
      self->setLevel(level);
      last = now();
    };
    h.press_from = now();
    edge(down);
    h.press_to = last;
    for (int i = 0; i < bounces; ++i) {
      std::this_thread::sleep_for(milliseconds(1));
      edge(!down);
      std::this_thread::sleep_for(milliseconds(1));
      edge(down);
    }
    std::this_thread::sleep_for(milliseconds(hold_ms));
    h.release_from = now();
    last = 0;
    edge(!down);
    h.release_to = last;
    // A stall in the hold or inside a write: the edge times are no longer the ones meant.
    if (h.release_from - h.press_to > hold_ms * kMs + 100 * kMs ||
        h.press_to - h.press_from > 30 * kMs || h.release_to - h.release_from > 30 * kMs)
      h.distorted = true;
    for (int i = 0; i < bounces; ++i) {
      std::this_thread::sleep_for(milliseconds(1));
      edge(down);
      std::this_thread::sleep_for(milliseconds(1));
      edge(!down);
    }
  }
  // Runs \a stimulus on a second thread while reading events, and redoes the whole run (up
  // to 4 times, the button restarted) when a guest stall distorted the stimulus.
  std::vector<ButtonEvent> drive(const std::function<void()>& stimulus, int first_timeout_ms,
                                 int quiet_ms) {
    std::vector<ButtonEvent> events;
    for (int attempt = 1; attempt <= 4; ++attempt) {
      hold_count_ = 0;
      read_allocations_ = 0;
      driver_ = std::thread(stimulus);
      events = readAll(first_timeout_ms, quiet_ms);
      driver_.join();
      bool distorted = false;
      for (int i = 0; i < hold_count_; ++i)
        distorted = distorted || holds_[i].distorted;
      if (!distorted)
        return events;
      std::printf("stimulus distorted by a guest stall (attempt %d), running it again\n", attempt);
      button_->cleanup();
      start(active_low_);
    }
    ADD_FAILURE() << "the guest stalled the stimulus four times running";
    return events;
  }
  // The event matches press number i as driven: its duration lies within the bracket of the
  // real hold, and it is long/short as that hold was (unless the bracket spans
  // the threshold).
  void expectMatchesHold(const ButtonEvent& e, int i) {
    if (driver_.joinable())
      driver_.join();
    const Hold& h = holds_[i];
    const std::int64_t shortest = h.release_from - h.press_to;
    const std::int64_t longest = h.release_to - h.press_from;
    // 50 ms slack: gpio-sim raises its interrupt through irq_work, which under TCG on a busy
    // host runs ticks after the write that made the edge (seen: 10 ms and more).
    EXPECT_GE(e.duration_ns, shortest - 50 * kMs) << "press " << i;
    EXPECT_LE(e.duration_ns, longest + 50 * kMs) << "press " << i;
    if (shortest - 50 * kMs >= kDebounce.long_press_ns) {
      EXPECT_EQ(e.press, ButtonPress::kLong) << "press " << i << " held " << shortest / kMs;
    }
    if (longest + 50 * kMs < kDebounce.long_press_ns) {
      EXPECT_EQ(e.press, ButtonPress::kShort) << "press " << i << " held " << longest / kMs;
    }
  }
  // Every event read until the button stays quiet for quiet_ms.
  std::vector<ButtonEvent> readAll(int first_timeout_ms, int quiet_ms) {
    std::vector<ButtonEvent> events;
    int timeout = first_timeout_ms;
    for (;;) {
      ButtonEvent e{};
      const std::uint64_t before = test::threadAllocations();
      const Status s = button_->read(e, timeout);
      read_allocations_ += test::threadAllocations() - before;
      if (s == Status::kTimeout)
        break;
      EXPECT_EQ(s, Status::kOk) << button_->lastError();
      if (s != Status::kOk)
        break;
      events.push_back(e);
      timeout = quiet_ms;
    }
    return events;
  }

  std::string pull_path_;
  std::uint64_t read_allocations_ = 0;  ///< heap allocations inside read(), this thread
  Hold holds_[8] = {};                  ///< the presses driven, in order
  int hold_count_ = 0;
  bool active_low_ = false;
  std::unique_ptr<GpioButton> button_;
  std::thread driver_;
};

TEST_F(SimButton, ShortPressGivesExactlyOneShortEvent) {
  // GIVEN an active-high button, released
  start(false);
  // WHEN pressed for 200 ms
  const auto t0 = std::chrono::steady_clock::now();
  const auto events = drive([this] { press(this, false, 200, 0); }, 3000, 600);
  // THEN exactly one short press of about 200 ms
  ASSERT_EQ(events.size(), 1u);
  expectMatchesHold(events[0], 0);
  // AND its timestamp is CLOCK_MONOTONIC, after the test started
  EXPECT_GE(events[0].timestamp_ns,
            std::chrono::duration_cast<std::chrono::nanoseconds>(t0.time_since_epoch()).count());
  EXPECT_EQ(button_->rawEdges(), 2u);
}

TEST_F(SimButton, BouncesOneMillisecondApartGiveOnePress) {
  // GIVEN an active-high button
  start(false);
  // WHEN pressed for 300 ms with 4 bounces at press and at release (edges ~1 ms apart)
  const auto events = drive([this] { press(this, false, 300, 4); }, 3000, 600);
  // THEN exactly one short press comes out (the v1 uAPI may merge edges 1 ms apart, so the
  // raw edge count is only bounded below)
  ASSERT_EQ(events.size(), 1u);
  expectMatchesHold(events[0], 0);
  EXPECT_GE(button_->rawEdges(), 2u);
  // AND read() allocated nothing while doing so (real-time path)
  EXPECT_EQ(read_allocations_, 0u);
}

TEST_F(SimButton, LongPressIsReportedAsLong) {
  // GIVEN an active-high button with long presses from 800 ms
  start(false);
  // WHEN held for 1200 ms, with bounces
  const auto events = drive([this] { press(this, false, 1200, 3); }, 4000, 600);
  // THEN one long press as long as the hold
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].press, ButtonPress::kLong);
  expectMatchesHold(events[0], 0);
}

TEST_F(SimButton, ActiveLowButtonIsPressedWhenPulledDown) {
  // GIVEN an active-low button (idle high)
  start(true);
  // WHEN pulled low for 200 ms
  const auto events = drive([this] { press(this, true, 200, 2); }, 3000, 600);
  // THEN one short press
  ASSERT_EQ(events.size(), 1u);
  expectMatchesHold(events[0], 0);
}

TEST_F(SimButton, SequenceOfPressesComesOutInOrder) {
  // GIVEN an active-high button
  start(false);
  // WHEN short, long, short presses follow each other 200 ms apart
  const auto sequence = [this] {
    press(this, false, 150, 2);
    std::this_thread::sleep_for(milliseconds(200));
    press(this, false, 1000, 2);
    std::this_thread::sleep_for(milliseconds(200));
    press(this, false, 150, 2);
  };
  const auto events = drive(sequence, 3000, 2000);  // the long press: 1.2 s between events
  // THEN exactly three events, in that order, with rising timestamps
  ASSERT_EQ(events.size(), 3u);
  for (int i = 0; i < 3; ++i)
    expectMatchesHold(events[static_cast<std::size_t>(i)], i);
  EXPECT_LT(events[0].timestamp_ns, events[1].timestamp_ns);
  EXPECT_LT(events[1].timestamp_ns, events[2].timestamp_ns);
}

TEST_F(SimButton, GlitchShorterThanSettleTimeGivesNothing) {
  // GIVEN an active-high button
  start(false);
  // WHEN the line spikes for ~1 ms
  const auto t0 = std::chrono::steady_clock::now();
  setLevel(true);
  std::this_thread::sleep_for(milliseconds(1));
  setLevel(false);
  const auto spike_ns = (std::chrono::steady_clock::now() - t0).count();
  // THEN no press within a second (unless the guest stalled the spike to near the settle time)
  ButtonEvent e{};
  const Status s = button_->read(e, 1000);
  if (spike_ns < kDebounce.settle_ns - 20 * kMs) {
    EXPECT_EQ(s, Status::kTimeout) << "spike of " << spike_ns / 1000 << " us became a press";
  }
  // (the v1 uAPI may merge the two edges of so short a spike into one event)
  EXPECT_GE(button_->rawEdges(), 1u);
}

TEST_F(SimButton, ChipRemovalGivesDisconnectedAndReconfigureRecovers) {
  // GIVEN an active button
  start(false);
  // WHEN the GPIO chip goes away under it (gpio-sim device taken down)
  setLive(false);
  // THEN read() reports kDisconnected
  ButtonEvent e{};
  EXPECT_EQ(button_->read(e, 1000), Status::kDisconnected) << button_->lastError();
  // WHEN the chip comes back THEN cleanup + configure + activate find the line again
  button_->cleanup();
  setLive(true);
  findPullFile();
  start(false);
  const auto events = drive([this] { press(this, false, 200, 0); }, 3000, 600);
  ASSERT_EQ(events.size(), 1u);
  expectMatchesHold(events[0], 0);
}

TEST_F(SimButton, UnknownLineNameIsAnError) {
  // GIVEN a line name no chip has THEN configure fails with a reason
  GpioButton b({.line_name = "no_such_line"});
  EXPECT_EQ(b.configure(), Status::kError);
  EXPECT_NE(b.lastError().find("no_such_line"), std::string::npos);
  ButtonEvent e{};
  EXPECT_EQ(b.read(e, 0), Status::kError);
}

}  // namespace
}  // namespace divsnav::hw
