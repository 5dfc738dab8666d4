// SocketCanBus, MotorControllerClient and the firmware model on the REAL vcan driver (run in
// the qemu guest by the kernel-test harness, which creates vcan0 and sets it up; root there).
// The firmware model runs on its own socket and thread, as the robot's controller would; the
// daemon side uses another socket; an independent raw socket checks what is on the wire.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <random>
#include <thread>

#include "dbc_reader.h"
#include "divsnav/common/clock.h"
#include "divsnav/hardware/motor_controller_client.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/hardware/motor_controller_transmitter.h"
#include "divsnav/hardware/socketcan_bus.h"
#include "divsnav/nav/wheel_odometry.h"
#include "divsnav_can.h"
#include "firmware_iface/model/firmware_model.h"

namespace {

using divsnav::hw::CanFrame;
using divsnav::hw::MotorControllerClient;
using divsnav::hw::MotorControllerConfig;
using divsnav::hw::MotorControllerHealth;
using divsnav::hw::SocketCanBus;
using divsnav::hw::SocketCanConfig;
using divsnav::hw::Status;

constexpr const char* kIf = "vcan0";
constexpr std::uint32_t kNode = DIVSNAV_CAN_DEFAULT_NODE_ID;

/// A plain raw CAN socket on vcan0, independent of the code under test.
class RawSocket {
 public:
  RawSocket() {
    fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, kIf, IFNAMSIZ - 1);
    if (fd_ < 0 || ::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0)
      return;
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    ok_ = ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~RawSocket() {
    if (fd_ >= 0)
      ::close(fd_);
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }
  bool send(std::uint32_t can_id, std::uint8_t len, const std::uint8_t* data = nullptr) {
    can_frame cf{};
    cf.can_id = can_id;
    cf.len = len;
    if (data != nullptr)
      std::memcpy(cf.data, data, std::min<std::size_t>(len, 8));
    return ::write(fd_, &cf, sizeof cf) == static_cast<ssize_t>(sizeof cf);
  }
  /// Waits up to \a timeout_ms for a frame with id \a can_id.
  bool receive(std::uint32_t can_id, can_frame& out, int timeout_ms) {
    const std::int64_t deadline =
        divsnav::common::monotonicNowNs() + std::int64_t{timeout_ms} * 1'000'000;
    while (divsnav::common::monotonicNowNs() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0)
        continue;
      if (::read(fd_, &out, sizeof out) == static_cast<ssize_t>(sizeof out) &&
          out.can_id == can_id) {
        return true;
      }
    }
    return false;
  }
  /// Sets the interface administratively up or down (SIOCSIFFLAGS; root in the guest).
  bool setLink(bool up) {
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, kIf, IFNAMSIZ - 1);
    if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) < 0)
      return false;
    if (up) {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
    } else {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags & ~IFF_UP);
    }
    return ::ioctl(fd_, SIOCSIFFLAGS, &ifr) == 0;
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
};

/// The firmware model on its own SocketCanBus and thread, stepped by the wall clock.
class FirmwareNode {
 public:
  FirmwareNode() : bus_(config()) {}
  ~FirmwareNode() { stop(); }
  FirmwareNode(const FirmwareNode&) = delete;
  FirmwareNode& operator=(const FirmwareNode&) = delete;

  bool start() {
    if (bus_.configure() != Status::kOk || bus_.activate() != Status::kOk)
      return false;
    running_ = true;
    thread_ = std::thread([this] { loop(); });
    return true;
  }
  void stop() {
    running_ = false;
    if (thread_.joinable())
      thread_.join();
  }
  divsnav::firmware::WheelPair wheelAngle() {
    std::lock_guard lock(mutex_);
    return model_.wheelAngle();
  }
  std::uint8_t state() {
    std::lock_guard lock(mutex_);
    return model_.state();
  }
  const divsnav::hw::SocketCanStats& busStats() const { return bus_.stats(); }

 private:
  static SocketCanConfig config() {
    SocketCanConfig c;
    c.interface = kIf;
    // Host → firmware commands of this node only.
    c.filters = {{divsnav_can_id(kNode, 0), 0x7E0, false}};
    c.reopen_interval_ms = 20;
    return c;
  }
  void loop() {
    std::int64_t model_ns = divsnav::common::monotonicNowNs();
    // Each frame acts at its receive time (a descheduled thread replays the set-points with
    // their real spacing instead of tripping the deadman), then time runs on to now.
    auto advanceTo = [&](std::int64_t t_ns) {
      if (t_ns > model_ns) {
        model_.step(static_cast<double>(t_ns - model_ns) * 1e-9);
        model_ns = t_ns;
      }
      CanFrame out;
      while (model_.popTransmit(out))
        (void)bus_.write(out);
    };
    while (running_) {
      CanFrame frame;
      const Status s = bus_.read(frame, 1);
      std::lock_guard lock(mutex_);
      if (s == Status::kOk) {
        advanceTo(frame.timestamp_ns);
        model_.receive(frame);
      }
      advanceTo(divsnav::common::monotonicNowNs());
    }
  }
  SocketCanBus bus_;
  divsnav::firmware::FirmwareModel model_;
  std::mutex mutex_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

SocketCanConfig hostConfig() {
  SocketCanConfig c;
  c.interface = kIf;
  c.filters = {{divsnav_can_id(kNode, 0), 0x7E0, false}};
  c.reopen_interval_ms = 20;
  return c;
}

class Vcan : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(raw_.ok()) << "vcan0 missing: run under the kernel-test harness (SETUP can)";
    ASSERT_TRUE(raw_.setLink(true));
    ASSERT_EQ(bus_.configure(), Status::kOk) << bus_.lastError();
    ASSERT_EQ(bus_.activate(), Status::kOk);
  }
  /// Polls the client for \a ms milliseconds, sending \a left/\a right every 20 ms when
  /// \a drive, feeding the odometry.
  void pump(int ms, bool drive, double left = 0, double right = 0) {
    const std::int64_t end = divsnav::common::monotonicNowNs() + std::int64_t{ms} * 1'000'000;
    std::int64_t next_send = 0;
    while (divsnav::common::monotonicNowNs() < end) {
      if (drive && divsnav::common::monotonicNowNs() >= next_send) {
        (void)client_.tx.sendWheelVelocity({left, right});
        next_send = divsnav::common::monotonicNowNs() + 20'000'000;
      }
      (void)client_.rx.poll(5);
      if (client_.rx.status().state == DIVSNAV_CAN_STATE_RUNNING)
        saw_running_ = true;
      divsnav::hw::EncoderSample s;
      while (client_.rx.popEncoderSample(s)) {
        EXPECT_GE(s.timestamp_ns, last_sample_ns_);
        last_sample_ns_ = s.timestamp_ns;
        (void)odo_.update(s.left_counts, s.right_counts);
      }
    }
  }
  RawSocket raw_;
  SocketCanBus bus_{hostConfig()};
  MotorControllerClient client_{bus_, MotorControllerConfig{}};
  divsnav::nav::WheelOdometry odo_;
  std::int64_t last_sample_ns_ = 0;
  bool saw_running_ = false;  ///< a heartbeat said RUNNING during pump()
};

TEST_F(Vcan, EncoderFramesBecomeTheRightOdometry) {
  // GIVEN the firmware model on its own socket
  FirmwareNode fw;
  ASSERT_TRUE(fw.start());
  const std::int64_t start = divsnav::common::monotonicNowNs();
  // WHEN the daemon side drives both wheels at 2 rad/s for 1.5 s, then stops commanding and
  // lets the firmware's deadman bring the wheels to rest (so the last report is final)
  pump(1500, true, 2.0, 2.0);
  EXPECT_TRUE(saw_running_);
  pump(800, false);
  // THEN the odometry from the received encoder frames equals the firmware's wheel travel
  // (0.1 m wheels), straight ahead. The odometry starts at the first sample (10 ms after the
  // firmware starts), by when the wheels may have begun to move: < 0.1 mm; allow 0.5 mm.
  const double truth_m = fw.wheelAngle().left * 0.1;
  EXPECT_GT(truth_m, 0.2);
  EXPECT_NEAR(odo_.distance(), truth_m, 5e-4);
  EXPECT_NEAR(odo_.pose().theta_rad, 0.0, 1e-6);
  // AND the receive timestamps are on CLOCK_MONOTONIC, within the run
  EXPECT_GT(last_sample_ns_, start);
  EXPECT_LE(last_sample_ns_, divsnav::common::monotonicNowNs());
  EXPECT_GT(client_.rx.stats().encoder_positions, 50u);  // 100 Hz nominal; TCG is slow
  EXPECT_EQ(client_.rx.stats().wrong_dlc + client_.rx.stats().unknown_id, 0u);
}

TEST_F(Vcan, SetpointsOnTheWireAreWhatTheDbcSays) {
  std::string error;
  const auto dbc = divsnav::test::readDbc(DIVSNAV_CAN_DBC_PATH, error);
  ASSERT_TRUE(dbc.has_value()) << error;
  const auto* sp = dbc->message("SET_WHEEL_VELOCITY");
  const auto* lim = dbc->message("SET_LIMITS");
  const auto* tmo = dbc->message("SET_COMMAND_TIMEOUT");
  ASSERT_TRUE(sp != nullptr && lim != nullptr && tmo != nullptr);

  // WHEN the client sends a set-point, limits and a timeout
  ASSERT_EQ(client_.tx.sendWheelVelocity({1.234, -0.5}), Status::kOk);
  // THEN an independent socket receives them with the DBC's id and DLC, and the DBC decodes
  // the values sent
  can_frame cf{};
  ASSERT_TRUE(raw_.receive(sp->id, cf, 1000));
  EXPECT_EQ(cf.len, sp->dlc);
  std::array<std::uint8_t, 8> bytes{};
  std::memcpy(bytes.data(), cf.data, 8);
  EXPECT_NEAR(sp->signal("left_velocity_setpoint")->decode(bytes), 1.234, 1e-9);
  EXPECT_NEAR(sp->signal("right_velocity_setpoint")->decode(bytes), -0.5, 1e-9);

  ASSERT_EQ(client_.tx.sendLimits(12.5, 40.0), Status::kOk);
  ASSERT_TRUE(raw_.receive(lim->id, cf, 1000));
  EXPECT_EQ(cf.len, lim->dlc);
  std::memcpy(bytes.data(), cf.data, 8);
  EXPECT_NEAR(lim->signal("max_velocity")->decode(bytes), 12.5, 1e-9);
  EXPECT_NEAR(lim->signal("max_accel")->decode(bytes), 40.0, 1e-9);

  ASSERT_EQ(client_.tx.sendCommandTimeout(250), Status::kOk);
  ASSERT_TRUE(raw_.receive(tmo->id, cf, 1000));
  EXPECT_EQ(cf.len, tmo->dlc);
  std::memcpy(bytes.data(), cf.data, 8);
  EXPECT_NEAR(tmo->signal("command_timeout")->decode(bytes), 250.0, 1e-9);
}

TEST_F(Vcan, SilenceIsDetectedWithinItsTimeout) {
  // GIVEN a healthy link
  FirmwareNode fw;
  ASSERT_TRUE(fw.start());
  pump(600, true, 1.0, 1.0);
  bool healthy = false;
  for (int i = 0; i < 100 && !healthy; ++i) {
    pump(20, true, 1.0, 1.0);
    healthy = client_.rx.health(divsnav::common::monotonicNowNs()) == MotorControllerHealth::kOk;
  }
  ASSERT_TRUE(healthy);
  // WHEN the firmware goes silent
  fw.stop();
  const std::int64_t stopped = divsnav::common::monotonicNowNs();
  std::int64_t encoder_lost_at = 0;
  std::int64_t heartbeat_lost_at = 0;
  while (divsnav::common::monotonicNowNs() - stopped < 2'000'000'000 && heartbeat_lost_at == 0) {
    (void)client_.rx.poll(5);
    const auto h = client_.rx.health(divsnav::common::monotonicNowNs());
    if (encoder_lost_at == 0 && h != MotorControllerHealth::kOk)
      encoder_lost_at = divsnav::common::monotonicNowNs();
    if (h == MotorControllerHealth::kHeartbeatLost)
      heartbeat_lost_at = divsnav::common::monotonicNowNs();
  }
  // THEN encoder silence shows after its 50 ms and heartbeat loss after its 300 ms, each
  // measured from the last frame received, within a 5 ms poll period plus slack for a TCG
  // guest sharing two host cores with other test VMs
  const MotorControllerConfig c;
  ASSERT_NE(encoder_lost_at, 0);
  ASSERT_NE(heartbeat_lost_at, 0);
  const std::int64_t since_encoder = encoder_lost_at - client_.rx.lastEncoderNs();
  const std::int64_t since_heartbeat = heartbeat_lost_at - client_.rx.status().timestamp_ns;
  std::printf("silence: encoder loss seen %.1f ms, heartbeat loss %.1f ms after the last frame\n",
              static_cast<double>(since_encoder) * 1e-6,
              static_cast<double>(since_heartbeat) * 1e-6);
  EXPECT_GT(since_encoder, c.encoder_timeout_ns);
  EXPECT_LT(since_encoder, c.encoder_timeout_ns + 200'000'000);
  EXPECT_GT(since_heartbeat, c.heartbeat_timeout_ns);
  EXPECT_LT(since_heartbeat, c.heartbeat_timeout_ns + 200'000'000);
}

TEST_F(Vcan, MalformedAndForeignFramesAreCountedNeverCrash) {
  // GIVEN frames with wrong DLCs, undefined commands, an extended id and another node's
  const std::uint8_t junk[8] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT), 3, junk));
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, DIVSNAV_CAN_CMD_ENCODER_POSITIONS), 0));
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, DIVSNAV_CAN_CMD_ENCODER_VELOCITIES), 7, junk));
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, 0x1F), 8, junk));
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, 0x00), 1, junk));
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, 0x01) | CAN_EFF_FLAG, 8, junk));    // not 11-bit
  ASSERT_TRUE(raw_.send(divsnav_can_id(9, DIVSNAV_CAN_CMD_HEARTBEAT), 8, junk));  // node 9
  // WHEN the client reads for a while
  pump(300, false);
  // THEN the kernel filter kept out the extended and the node-9 frame, and the rest is
  // counted: 3 wrong DLCs, 2 unknown ids, nothing decoded
  EXPECT_EQ(client_.rx.stats().wrong_dlc, 3u);
  EXPECT_EQ(client_.rx.stats().unknown_id, 2u);
  EXPECT_EQ(client_.rx.stats().other_nodes, 0u);
  EXPECT_EQ(client_.rx.stats().heartbeats, 0u);
  EXPECT_EQ(client_.rx.stats().encoder_positions, 0u);
  EXPECT_EQ(bus_.stats().rx_frames, 5u);

  // AND 2000 random frames of this node (any command, any DLC 0 … 8, random bytes) are all
  // accounted for, without a crash
  std::mt19937 rng(7);
  std::uint64_t expected_bad = 0;
  std::uint64_t sent = 0;
  for (int i = 0; i < 2000; ++i) {
    const std::uint32_t cmd = rng() % 32;
    const auto len = static_cast<std::uint8_t>(rng() % 9);
    std::uint8_t data[8];
    for (auto& b : data)
      b = static_cast<std::uint8_t>(rng());
    const int dlc = divsnav_can_dlc_of(cmd);
    if (dlc < 0 || dlc != len)
      ++expected_bad;
    ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, cmd), len, data));
    ++sent;
    if (i % 32 == 31) {
      // Let the reader catch up so the socket's receive queue never overflows, however slow
      // the guest is (a drop would show in rx_dropped and break the count below).
      const std::int64_t deadline = divsnav::common::monotonicNowNs() + 2'000'000'000;
      while (bus_.stats().rx_frames < 5 + sent && divsnav::common::monotonicNowNs() < deadline)
        pump(2, false);
    }
  }
  pump(300, false);
  EXPECT_EQ(bus_.stats().rx_dropped, 0u);
  EXPECT_EQ(bus_.stats().rx_frames, 5u + sent);
  const auto& s = client_.rx.stats();
  EXPECT_EQ(s.wrong_dlc + s.unknown_id, 5u + expected_bad);
}

TEST_F(Vcan, InterfaceDownAndUpIsADisconnectAndARecovery) {
  // GIVEN a working bus
  CanFrame f;
  f.id = divsnav_can_id(kNode, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY);
  f.dlc = 4;
  ASSERT_EQ(bus_.write(f), Status::kOk);
  // WHEN the interface goes down
  ASSERT_TRUE(raw_.setLink(false));
  // THEN reads and writes report kDisconnected (and do not spin: read waits its timeout)
  CanFrame in;
  Status r = Status::kOk;
  for (int i = 0; i < 10 && r != Status::kDisconnected; ++i)
    r = bus_.read(in, 20);
  EXPECT_EQ(r, Status::kDisconnected) << bus_.lastError();
  EXPECT_EQ(bus_.write(f), Status::kDisconnected);
  const std::int64_t t0 = divsnav::common::monotonicNowNs();
  EXPECT_EQ(bus_.read(in, 50), Status::kDisconnected);
  EXPECT_GE(divsnav::common::monotonicNowNs() - t0,
            49'000'000);  // waited its whole timeout: no spinning caller
  EXPECT_GE(bus_.stats().disconnects, 1u);
  // WHEN it comes back up
  ASSERT_TRUE(raw_.setLink(true));
  // THEN the bus reopens by itself (the receiving role does it: the daemon's receive thread
  // reads all the time) and frames flow both ways again
  Status w = Status::kDisconnected;
  for (int i = 0; i < 50 && (w != Status::kOk || bus_.stats().reopens == 0); ++i) {
    (void)bus_.read(in, 0);
    w = bus_.write(f);
    if (w != Status::kOk || bus_.stats().reopens == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(w, Status::kOk) << bus_.lastWriteError();
  EXPECT_GE(bus_.stats().reopens, 1u);
  can_frame cf{};
  EXPECT_TRUE(raw_.receive(f.id, cf, 1000));
  const std::uint8_t hb[8] = {0, 0, 0, 0, DIVSNAV_CAN_STATE_IDLE, 1, 0, 0};
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT), 8, hb));
  Status got = Status::kTimeout;
  for (int i = 0; i < 20 && got != Status::kOk; ++i)
    got = bus_.read(in, 50);
  ASSERT_EQ(got, Status::kOk) << bus_.lastError();
  EXPECT_EQ(in.id, divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT));
}

TEST_F(Vcan, FirmwareDeadmanStopsTheWheelsWhenTheDaemonStopsSending) {
  // GIVEN the firmware driving at 3 rad/s on the daemon's set-points
  FirmwareNode fw;
  ASSERT_TRUE(fw.start());
  pump(800, true, 3.0, 3.0);
  ASSERT_TRUE(saw_running_);
  // WHEN the daemon stops sending (as if it died) for the 200 ms deadman + the ramp down
  pump(1000, false);
  // THEN the firmware reports IDLE with COMMAND_TIMEOUT and its wheels stand still
  EXPECT_EQ(fw.state(), DIVSNAV_CAN_STATE_IDLE);
  EXPECT_EQ(client_.rx.status().state, DIVSNAV_CAN_STATE_IDLE);
  EXPECT_TRUE(client_.rx.status().error_bits & DIVSNAV_CAN_ERROR_COMMAND_TIMEOUT);
  const double a = fw.wheelAngle().left;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_NEAR(fw.wheelAngle().left, a, 1e-3);
}

TEST_F(Vcan, FwsimToolSpeaksTheProtocol) {
  // GIVEN tools/divs-fwsim started on vcan0 as a separate process
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl(DIVS_FWSIM_PATH, DIVS_FWSIM_PATH, "--interface", kIf, "--duration-s", "30",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // WHEN it has had time to start (the binary loads over 9p under TCG: allow 10 s)
  for (int i = 0; i < 100 && client_.rx.stats().heartbeats < 2; ++i)
    pump(100, false);
  ASSERT_GE(client_.rx.stats().heartbeats, 2u) << "no heartbeat from divs-fwsim";
  // AND the daemon side turns the robot on the spot, left wheel forward, right backward
  pump(1000, true, 2.0, -2.0);
  // THEN the firmware runs, and the odometry turned clockwise without travelling
  EXPECT_EQ(client_.rx.status().state, DIVSNAV_CAN_STATE_RUNNING);
  EXPECT_LT(odo_.pose().theta_rad, -0.2);
  EXPECT_NEAR(odo_.distance(), 0.0, 1e-3);
  // AND SIGTERM ends it cleanly
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST_F(Vcan, InterfaceRemovedAndRecreatedIsFoundAgain) {
  // GIVEN a working bus WHEN vcan0 is deleted (the USB-CAN adapter unplugged)
  ASSERT_EQ(std::system("ip link del dev vcan0"), 0);
  // THEN reads report kDisconnected
  CanFrame in;
  Status r = Status::kOk;
  for (int i = 0; i < 10 && r != Status::kDisconnected; ++i)
    r = bus_.read(in, 20);
  EXPECT_EQ(r, Status::kDisconnected) << bus_.lastError();
  // WHEN it is created again (a new ifindex)
  ASSERT_EQ(std::system("ip link add dev vcan0 type vcan && ip link set vcan0 up"), 0);
  RawSocket raw;  // the fixture's raw socket was bound to the old interface
  ASSERT_TRUE(raw.ok());
  // THEN the bus binds to the new interface by itself and receives again
  const std::uint8_t hb[8] = {0, 0, 0, 0, DIVSNAV_CAN_STATE_IDLE, 1, 0, 0};
  Status got = Status::kTimeout;
  for (int i = 0; i < 40 && got != Status::kOk; ++i) {
    ASSERT_TRUE(raw.send(divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT), 8, hb));
    got = bus_.read(in, 50);
  }
  ASSERT_EQ(got, Status::kOk) << bus_.lastError();
  EXPECT_EQ(in.id, divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT));
  EXPECT_GE(bus_.stats().reopens, 1u);
}

/// The receiving role on its own thread, as in the daemon: polls until stopped.
class ReceiveThread {
 public:
  explicit ReceiveThread(divsnav::hw::MotorControllerReceiver& rx) : rx_(rx) {
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        (void)rx_.poll(5);
        divsnav::hw::EncoderSample sample;
        while (rx_.popEncoderSample(sample)) {
        }
        observed_.store(rx_.stats().observed_setpoints);
        last_left_.store(rx_.observedSetpoint().wheel_speed_radps.left);
      }
    });
  }
  ~ReceiveThread() { join(); }
  ReceiveThread(const ReceiveThread&) = delete;
  ReceiveThread& operator=(const ReceiveThread&) = delete;
  void join() {
    stop_.store(true);
    if (thread_.joinable())
      thread_.join();
  }
  /// Polls up to \a timeout_ms for at least \a n observed set-points.
  std::uint64_t waitObserved(std::uint64_t n, int timeout_ms) const {
    const std::int64_t deadline =
        divsnav::common::monotonicNowNs() + std::int64_t{timeout_ms} * 1'000'000;
    while (observed_.load() < n && divsnav::common::monotonicNowNs() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return observed_.load();
  }
  std::atomic<std::uint64_t> observed_{0};
  std::atomic<double> last_left_{0.0};

 private:
  divsnav::hw::MotorControllerReceiver& rx_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(Vcan, OwnSetpointsAreNotAnotherCommanderButOtherSocketsAre) {
  // GIVEN the daemon's two roles on one SocketCanBus: the receiver on its own thread, the
  // transmitter on this one (the command loop), and an independent socket watching the wire
  divsnav::hw::MotorControllerReceiver rx(bus_, MotorControllerConfig{});
  divsnav::hw::MotorControllerTransmitter tx(bus_, MotorControllerConfig{});
  ReceiveThread receiving(rx);
  // WHEN the transmitter sends 200 set-points while the receiver reads, concurrently
  const std::uint32_t sp_id = divsnav_can_id(kNode, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY);
  int on_wire = 0;
  for (int i = 0; i < 200; ++i) {
    ASSERT_EQ(tx.sendWheelVelocity({1.0, 1.0}), Status::kOk) << bus_.lastWriteError();
    can_frame cf{};
    if (raw_.receive(sp_id, cf, 100))
      ++on_wire;
  }
  // THEN every one was on the bus (other sockets on the host see them: loopback is on) …
  EXPECT_EQ(on_wire, 200);
  EXPECT_EQ(tx.stats().frames_sent, 200u);
  // … but the daemon's own receiver never took one for another commander
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(receiving.observed_.load(), 0u);

  // WHEN another process (a joystick node on the same host) sends 50 set-points
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    SocketCanBus other(hostConfig());
    if (other.configure() != Status::kOk || other.activate() != Status::kOk)
      ::_exit(2);
    divsnav::hw::MotorControllerTransmitter joystick(other, MotorControllerConfig{});
    for (int i = 0; i < 50; ++i) {
      if (joystick.sendWheelVelocity({0.75, -0.5}) != Status::kOk)
        ::_exit(3);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  // AND another socket of this process sends 10 more
  SocketCanBus second(hostConfig());
  ASSERT_EQ(second.configure(), Status::kOk) << second.lastError();
  ASSERT_EQ(second.activate(), Status::kOk);
  divsnav::hw::MotorControllerTransmitter other_tx(second, MotorControllerConfig{});
  for (int i = 0; i < 10; ++i)
    ASSERT_EQ(other_tx.sendWheelVelocity({0.25, 0.25}), Status::kOk);
  // THEN the receiver saw all 60 as another commander's, with their values, and still none of
  // the daemon's own (which keeps sending meanwhile)
  for (int i = 0; i < 20; ++i)
    ASSERT_EQ(tx.sendWheelVelocity({1.0, 1.0}), Status::kOk);
  EXPECT_EQ(receiving.waitObserved(60, 3000), 60u);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  receiving.join();
  EXPECT_EQ(rx.stats().observed_setpoints, 60u);
  EXPECT_DOUBLE_EQ(rx.observedSetpoint().wheel_speed_radps.left, 0.25);
  EXPECT_EQ(rx.stats().wrong_dlc + rx.stats().unknown_id, 0u);
}

TEST_F(Vcan, ReceivingAndTransmittingThreadsSurviveAnInterfaceOutage) {
  // GIVEN the firmware model, the receiver on its own thread and the transmitter here
  FirmwareNode fw;
  ASSERT_TRUE(fw.start());
  divsnav::hw::MotorControllerReceiver rx(bus_, MotorControllerConfig{});
  divsnav::hw::MotorControllerTransmitter tx(bus_, MotorControllerConfig{});
  std::atomic<std::uint64_t> heartbeats{0};
  std::atomic<bool> stop{false};
  std::thread receiving([&] {
    while (!stop.load()) {
      (void)rx.poll(5);
      divsnav::hw::EncoderSample sample;
      while (rx.popEncoderSample(sample)) {
      }
      heartbeats.store(rx.stats().heartbeats);
    }
  });
  auto sendFor = [&](int ms) {
    int ok = 0;
    const std::int64_t end = divsnav::common::monotonicNowNs() + std::int64_t{ms} * 1'000'000;
    while (divsnav::common::monotonicNowNs() < end) {
      if (tx.sendWheelVelocity({0.5, 0.5}) == Status::kOk)
        ++ok;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return ok;
  };
  EXPECT_GT(sendFor(300), 0);
  // WHEN the interface goes down for a while, with both threads running
  ASSERT_TRUE(raw_.setLink(false));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const int while_down = sendFor(300);
  ASSERT_TRUE(raw_.setLink(true));
  // THEN nothing went out while it was down, and afterwards both directions work again
  EXPECT_EQ(while_down, 0);
  const std::uint64_t before = heartbeats.load();
  EXPECT_GT(sendFor(1000), 0);
  EXPECT_GT(heartbeats.load(), before);
  stop.store(true);
  receiving.join();
  EXPECT_GE(bus_.stats().disconnects, 1u);
}

TEST_F(Vcan, FramesTheKernelDropsAreCounted) {
  // GIVEN a bus with a tiny receive buffer that nobody reads while 500 frames arrive
  SocketCanConfig c = hostConfig();
  c.receive_buffer_bytes = 4096;
  SocketCanBus small(c);
  ASSERT_EQ(small.configure(), Status::kOk) << small.lastError();
  ASSERT_EQ(small.activate(), Status::kOk);
  const std::uint8_t hb[8] = {0, 0, 0, 0, DIVSNAV_CAN_STATE_IDLE, 0, 0, 0};
  for (int i = 0; i < 500; ++i) {
    ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT), 8, hb));
  }
  // WHEN everything queued is read, and one more frame arrives (the kernel reports its drop
  // count with each frame, as of when that frame was queued)
  CanFrame f;
  while (small.read(f, 50) == Status::kOk) {
  }
  ASSERT_TRUE(raw_.send(divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT), 8, hb));
  ASSERT_EQ(small.read(f, 1000), Status::kOk);
  // THEN the frames that did not fit are counted, and none is unaccounted for
  EXPECT_GT(small.stats().rx_dropped, 0u);
  EXPECT_LT(small.stats().rx_frames, 501u);
  EXPECT_EQ(small.stats().rx_frames + small.stats().rx_dropped, 501u);
}

}  // namespace
