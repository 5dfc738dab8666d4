// SocketCanBus logic that needs no CAN driver, on an AF_UNIX datagram socketpair carrying
// struct can_frame records: framing, timestamps, error frames, the full-queue policy (only the
// latest frame per id is kept), peer loss, lifecycle refusals, a reader and a writer thread. The
// real driver is covered by test_can_vcan (label kernel).
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <ctime>
#include <thread>
#include <vector>

#include "divsnav/common/clock.h"
#include "divsnav/hardware/socketcan_bus.h"

namespace {

using divsnav::hw::CanFrame;
using divsnav::hw::SocketCanBus;
using divsnav::hw::SocketCanConfig;
using divsnav::hw::Status;

class SocketPairBus : public ::testing::Test {
 protected:
  void SetUp() override {
    int fds[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0, fds), 0);
    peer_ = fds[1];
    ASSERT_EQ(bus_.configureWithSocket(fds[0]), Status::kOk);
    ASSERT_EQ(bus_.activate(), Status::kOk);
  }
  void TearDown() override {
    if (peer_ >= 0)
      ::close(peer_);
  }
  /// Reads every record the bus sent; returns them.
  std::vector<can_frame> drainPeer() {
    std::vector<can_frame> out;
    can_frame cf{};
    while (::recv(peer_, &cf, sizeof cf, MSG_DONTWAIT) == static_cast<ssize_t>(sizeof cf)) {
      out.push_back(cf);
    }
    return out;
  }
  SocketCanBus bus_{SocketCanConfig{}};
  int peer_ = -1;
};

TEST_F(SocketPairBus, WrittenFramesAreRawCanFrames) {
  // GIVEN an 11-bit frame and a 29-bit frame
  CanFrame f;
  f.id = 0x2D;
  f.dlc = 4;
  f.data = {1, 2, 3, 4, 9, 9, 9, 9};
  CanFrame e;
  e.id = 0x1ABCDEF0;
  e.extended = true;
  e.dlc = 1;
  e.data[0] = 0x55;
  // WHEN written
  ASSERT_EQ(bus_.write(f), Status::kOk);
  ASSERT_EQ(bus_.write(e), Status::kOk);
  // THEN the peer sees struct can_frame with the flags, DLC and only the DLC's bytes
  const auto got = drainPeer();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].can_id, 0x2Du);
  EXPECT_EQ(got[0].len, 4);
  EXPECT_EQ(got[0].data[3], 4);
  EXPECT_EQ(got[0].data[4], 0);
  EXPECT_EQ(got[1].can_id, 0x1ABCDEF0u | CAN_EFF_FLAG);
  EXPECT_EQ(bus_.stats().tx_frames, 2u);
}

TEST_F(SocketPairBus, ReceivedFramesCarryMonotonicTimestamps) {
  // GIVEN a frame sent by the peer between two monotonic clock readings
  can_frame cf{};
  cf.can_id = 0x21;
  cf.len = 8;
  cf.data[7] = 0xAA;
  const std::int64_t before = divsnav::common::monotonicNowNs();
  ASSERT_EQ(::send(peer_, &cf, sizeof cf, 0), static_cast<ssize_t>(sizeof cf));
  const std::int64_t after = divsnav::common::monotonicNowNs();
  // WHEN read
  CanFrame f;
  ASSERT_EQ(bus_.read(f, 100), Status::kOk);
  // THEN id, DLC, data, and a kernel timestamp on CLOCK_MONOTONIC inside the window
  // (realtime→monotonic offset is read at receive; allow 1 ms for clock skew)
  EXPECT_EQ(f.id, 0x21u);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.error);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(f.data[7], 0xAA);
  EXPECT_GE(f.timestamp_ns, before - 1'000'000);
  EXPECT_LE(f.timestamp_ns, after + 1'000'000);
  // AND nothing else waits: a poll times out
  EXPECT_EQ(bus_.read(f, 10), Status::kTimeout);
}

TEST_F(SocketPairBus, ErrorFramesAreReportedAndCounted) {
  // GIVEN a bus-off + controller-problem error frame from the kernel side
  can_frame cf{};
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL;
  cf.len = CAN_ERR_DLC;
  cf.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  ASSERT_EQ(::send(peer_, &cf, sizeof cf, 0), static_cast<ssize_t>(sizeof cf));
  CanFrame f;
  ASSERT_EQ(bus_.read(f, 100), Status::kOk);
  // THEN it arrives as an error frame with the class bits and details intact
  EXPECT_TRUE(f.error);
  EXPECT_EQ(f.id, static_cast<std::uint32_t>(CAN_ERR_BUSOFF | CAN_ERR_CRTL));
  EXPECT_EQ(f.data[1], CAN_ERR_CRTL_TX_PASSIVE);
  EXPECT_EQ(bus_.stats().bus_off, 1u);
  EXPECT_EQ(bus_.stats().controller_problems, 1u);
  EXPECT_EQ(bus_.stats().rx_frames, 0u);
}

TEST_F(SocketPairBus, FullQueueKeepsOnlyTheLatestFramePerId) {
  // GIVEN a peer that does not read, and set-points written until the queue is full
  CanFrame sp;
  sp.id = 0x2D;
  sp.dlc = 4;
  int written = 0;
  while (bus_.pendingCount() == 0 && written < 100000) {
    sp.data[0] = static_cast<std::uint8_t>(written);
    ASSERT_EQ(bus_.write(sp), Status::kOk);
    ++written;
  }
  ASSERT_EQ(bus_.pendingCount(), 1u) << "the socket buffer never filled";
  const auto sent_before_full = bus_.stats().tx_frames;
  // WHEN 10 more set-points (values 200 … 209) and one estop arrive while it is still full
  for (int i = 0; i < 10; ++i) {
    sp.data[0] = static_cast<std::uint8_t>(200 + i);
    ASSERT_EQ(bus_.write(sp), Status::kOk);
  }
  CanFrame estop;
  estop.id = 0x22;
  ASSERT_EQ(bus_.write(estop), Status::kOk);
  // THEN only one set-point and the estop are kept
  EXPECT_EQ(bus_.pendingCount(), 2u);
  EXPECT_EQ(bus_.stats().tx_replaced, 10u);
  // WHEN the peer drains its queue and a read comes (the receiving role)
  auto got = drainPeer();
  EXPECT_EQ(got.size(), sent_before_full);
  CanFrame dummy;
  EXPECT_EQ(bus_.read(dummy, 0), Status::kTimeout);
  // THEN nothing is sent: the kept frames belong to the transmitting role
  EXPECT_TRUE(drainPeer().empty());
  EXPECT_EQ(bus_.pendingCount(), 2u);
  // WHEN the next write comes (a clear-errors)
  CanFrame clear;
  clear.id = 0x23;
  ASSERT_EQ(bus_.write(clear), Status::kOk);
  // THEN exactly the latest set-point (209), then the estop, then the new frame went out
  got = drainPeer();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].can_id, 0x2Du);
  EXPECT_EQ(got[0].data[0], 209);
  EXPECT_EQ(got[1].can_id, 0x22u);
  EXPECT_EQ(got[2].can_id, 0x23u);
  EXPECT_EQ(bus_.pendingCount(), 0u);
}

TEST_F(SocketPairBus, RecordsThatAreNotClassicFramesAreRefusedAndReadingGoesOn) {
  // GIVEN a 3-byte record, a CAN FD sized record (72 bytes) and then a valid frame
  const std::uint8_t shorty[3] = {1, 2, 3};
  ASSERT_EQ(::send(peer_, shorty, sizeof shorty, 0), 3);
  std::uint8_t fd_sized[72] = {};
  ASSERT_EQ(::send(peer_, fd_sized, sizeof fd_sized, 0), 72);
  can_frame ok{};
  ok.can_id = 0x29;
  ok.len = 8;
  ASSERT_EQ(::send(peer_, &ok, sizeof ok, 0), static_cast<ssize_t>(sizeof ok));
  // WHEN read THEN the first two are errors with a reason, and the valid one still arrives
  CanFrame f;
  EXPECT_EQ(bus_.read(f, 100), Status::kError);
  EXPECT_NE(bus_.lastError().find("not a classic CAN frame"), std::string::npos);
  EXPECT_EQ(bus_.read(f, 100), Status::kError);
  ASSERT_EQ(bus_.read(f, 100), Status::kOk);
  EXPECT_EQ(f.id, 0x29u);
  EXPECT_EQ(bus_.stats().rx_frames, 1u);
}

TEST_F(SocketPairBus, AnOversizedDlcFromTheKernelIsClampedToEight) {
  // GIVEN a record claiming 15 data bytes (a classic frame can carry 8)
  can_frame cf{};
  cf.can_id = 0x21;
  cf.len = 15;
  ASSERT_EQ(::send(peer_, &cf, sizeof cf, 0), static_cast<ssize_t>(sizeof cf));
  CanFrame f;
  ASSERT_EQ(bus_.read(f, 100), Status::kOk);
  // THEN the frame says 8, never more than its data array holds
  EXPECT_EQ(f.dlc, 8);
}

TEST_F(SocketPairBus, LosingThePeerIsADisconnect) {
  ::close(peer_);
  peer_ = -1;
  CanFrame f;
  f.id = 0x2D;
  f.dlc = 4;
  // WHEN the other end is gone THEN write and read report kDisconnected, with a reason
  EXPECT_EQ(bus_.write(f), Status::kDisconnected);
  EXPECT_NE(bus_.lastWriteError().find("socketcan"), std::string::npos);
  EXPECT_EQ(bus_.read(f, 0), Status::kDisconnected);
  EXPECT_EQ(bus_.stats().disconnects, 1u);
}

TEST_F(SocketPairBus, OneThreadReadsWhileAnotherWrites) {
  // GIVEN a peer echoing nothing but sending 5000 frames, and the bus's two roles on two
  // threads (run it under ThreadSanitizer to check they share nothing unsynchronised)
  constexpr int kFrames = 5000;
  std::atomic<bool> reading{true};
  int received = 0;
  std::thread reader([&] {
    CanFrame f;
    while (reading.load() || received < kFrames) {
      const Status st = bus_.read(f, 5);
      if (st == Status::kOk) {
        ++received;
      } else if (st != Status::kTimeout) {
        break;
      }
      if (!reading.load() && st == Status::kTimeout)
        break;
    }
  });
  int written = 0;
  std::thread writer([&] {
    CanFrame f;
    f.id = 0x2D;
    f.dlc = 4;
    for (int i = 0; i < kFrames; ++i) {
      f.data[0] = static_cast<std::uint8_t>(i);
      if (bus_.write(f) == Status::kOk)
        ++written;
    }
  });
  // WHEN the peer sends while the writer writes and drains what it receives
  can_frame cf{};
  cf.can_id = 0x21;
  cf.len = 8;
  std::size_t drained = 0;
  for (int i = 0; i < kFrames; ++i) {
    while (::send(peer_, &cf, sizeof cf, MSG_DONTWAIT) != static_cast<ssize_t>(sizeof cf))
      drained += drainPeer().size();
    if (i % 64 == 0)
      drained += drainPeer().size();
  }
  writer.join();
  const std::int64_t deadline = divsnav::common::monotonicNowNs() + 5'000'000'000;
  // (the writer has finished: its counters may be read here)
  while (drained + bus_.pendingCount() + bus_.stats().tx_replaced <
             static_cast<std::size_t>(kFrames) &&
         divsnav::common::monotonicNowNs() < deadline)
    drained += drainPeer().size();
  reading.store(false);
  reader.join();
  // THEN every frame arrived each way (kept-back frames go out on a later write, so the
  // writer's last few may still be kept; none is lost: the ids are all equal, so a kept
  // frame is replaced by a newer one and counted)
  EXPECT_EQ(received, kFrames);
  EXPECT_EQ(written, kFrames);
  EXPECT_EQ(drained + bus_.pendingCount() + bus_.stats().tx_replaced,
            static_cast<std::size_t>(kFrames));
  EXPECT_EQ(bus_.stats().rx_frames, static_cast<std::uint64_t>(kFrames));
}

TEST_F(SocketPairBus, InvalidFramesAreRefused) {
  CanFrame f;
  f.dlc = 9;
  EXPECT_EQ(bus_.write(f), Status::kError);
  f.dlc = 0;
  f.id = 0x800;  // 12 bits without the extended flag
  EXPECT_EQ(bus_.write(f), Status::kError);
  f.id = 0x1;
  f.error = true;
  EXPECT_EQ(bus_.write(f), Status::kError);
  EXPECT_TRUE(drainPeer().empty());
}

TEST(SocketCanBusLifecycle, RefusesWorkOutsideTheActiveState) {
  // GIVEN a bus that was never configured
  SocketCanBus bus(SocketCanConfig{});
  CanFrame f;
  // THEN read, write, activate and deactivate refuse with kError and say why
  EXPECT_EQ(bus.read(f, 0), Status::kError);
  EXPECT_EQ(bus.write(f), Status::kError);
  EXPECT_NE(bus.lastError().find("not active"), std::string::npos);
  EXPECT_EQ(bus.activate(), Status::kError);
  EXPECT_EQ(bus.deactivate(), Status::kError);
  EXPECT_EQ(bus.lifecycle(), divsnav::hw::Lifecycle::kUnconfigured);
}

TEST(SocketCanBusLifecycle, BadInterfaceNamesAreRefusedBeforeAnySyscall) {
  SocketCanConfig config;
  config.interface = "";
  SocketCanBus empty(config);
  EXPECT_EQ(empty.configure(), Status::kError);
  config.interface = "a-name-far-too-long-for-ifnamsiz";
  SocketCanBus longer(config);
  EXPECT_EQ(longer.configure(), Status::kError);
  EXPECT_NE(longer.lastError().find("1 to 15"), std::string::npos);
  config.interface = "vcan0";
  config.filters.resize(17);
  SocketCanBus filters(config);
  EXPECT_EQ(filters.configure(), Status::kError);
}

}  // namespace
