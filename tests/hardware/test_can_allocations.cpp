// The CAN real-time path allocates nothing after start-up: SocketCanBus read/write (also when
// the queue is full and when the peer is gone), MotorControllerClient poll/handle/send,
// WheelOdometry, OdometryReceiver, WheelCommandSender, OdometryHistory and the firmware model's
// receive/step/popTransmit. Every operator new in this binary is counted.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <sys/socket.h>
#include <unistd.h>

#include <vector>

#include "allocation_counter.h"
#include "divsnav/hardware/motor_controller_client.h"
#include "divsnav/hardware/odometry_receiver.h"
#include "divsnav/hardware/socketcan_bus.h"
#include "divsnav/hardware/wheel_command_sender.h"
#include "divsnav/nav/odometry_history.h"
#include "divsnav/nav/wheel_odometry.h"
#include "divsnav_can.h"
#include "firmware_iface/model/firmware_model.h"

namespace {

using divsnav::hw::CanFrame;
using divsnav::hw::Status;

TEST(CanAllocations, SteadyStateCanPathAllocatesNothing) {
  // GIVEN a bus on a socketpair, the client, odometry and a firmware model, all set up
  int fds[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0, fds), 0);
  divsnav::hw::SocketCanBus bus(divsnav::hw::SocketCanConfig{});
  ASSERT_EQ(bus.configureWithSocket(fds[0]), Status::kOk);
  ASSERT_EQ(bus.activate(), Status::kOk);
  divsnav::hw::MotorControllerClient client(bus, divsnav::hw::MotorControllerConfig{});
  divsnav::nav::WheelOdometry odo;
  divsnav::firmware::FirmwareModel model;
  // The drive-base link's two roles and the odometry history, as the daemon holds them.
  divsnav::hw::OdometryReceiver receiver(bus, divsnav::hw::MotorControllerConfig{},
                                         divsnav::nav::WheelOdometryConfig{});
  divsnav::hw::WheelCommandSender sender(bus, divsnav::hw::MotorControllerConfig{},
                                         divsnav::msg::RobotGeometry{});
  divsnav::nav::OdometryHistory history;
  ASSERT_FALSE(history.configure(64, 20'000'000).has_value());

  // A heartbeat as the kernel would deliver it, sent by the peer for bus.read() to take.
  can_frame hb{};
  hb.can_id = divsnav_can_id(DIVSNAV_CAN_DEFAULT_NODE_ID, DIVSNAV_CAN_CMD_HEARTBEAT);
  hb.len = 8;

  {  // the counter does count
    const std::uint64_t c0 = divsnav::test::allocations();
    auto* probe = new std::vector<int>(3);
    delete probe;
    ASSERT_GE(divsnav::test::allocations() - c0, 2u);
  }
  const std::uint64_t before = divsnav::test::allocations();
  // WHEN 2000 cycles run: the model steps and its frames go into the client, the odometry
  // integrates, the peer's heartbeats come in through bus.read(), set-points go out through
  // bus.write() (the peer never reads them, so the queue fills and keep-latest runs too)
  for (int i = 0; i < 2000; ++i) {
    model.step(0.001);
    CanFrame f;
    while (model.popTransmit(f))
      client.rx.handle(f);
    divsnav::hw::EncoderSample s;
    while (client.rx.popEncoderSample(s))
      (void)odo.update(s.left_counts, s.right_counts);
    if (i % 10 == 0) {
      ASSERT_EQ(::send(fds[1], &hb, sizeof hb, MSG_DONTWAIT), static_cast<ssize_t>(sizeof hb));
    }
    (void)client.rx.poll(0);
    (void)client.tx.sendWheelVelocity({1.0, 1.0});
    CanFrame sp;
    sp.id = divsnav_can_id(DIVSNAV_CAN_DEFAULT_NODE_ID, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY);
    const divsnav_can_set_wheel_velocity v{1.0f, 1.0f};
    sp.dlc = divsnav_can_pack_set_wheel_velocity(&v, sp.data.data());
    model.receive(sp);
    (void)client.rx.health(i);
    (void)sender.send(divsnav::msg::VelocityCommand{i, {0.3, 0.1}, {}}, i);
    (void)receiver.poll(0, &history);
    // Odometry samples into the history (the bus here carries no encoder frames).
    divsnav::msg::Odometry o;
    o.timestamp_ns = i * 1'000'000;
    o.distance_m = 1e-3 * i;
    (void)history.push(o);
    (void)history.at(o.timestamp_ns - 1'500'000);
  }
  // AND the peer goes away (error text is written on this path)
  ::close(fds[1]);
  CanFrame f;
  f.id = 0x2D;
  f.dlc = 4;
  for (int i = 0; i < 10; ++i) {
    (void)bus.write(f);
    (void)bus.read(f, 0);
  }
  const std::uint64_t after = divsnav::test::allocations();
  // THEN nothing was allocated
  EXPECT_EQ(after - before, 0u);
  EXPECT_GT(bus.stats().tx_replaced, 0u);               // the full-queue path did run
  EXPECT_EQ(client.rx.stats().heartbeats, 200u + 21u);  // the peer's + the model's (10 Hz, 2 s)
  EXPECT_GT(client.rx.stats().encoder_positions, 100u);
  EXPECT_GT(odo.distance(), 0.0);
  EXPECT_GE(bus.stats().disconnects, 1u);
}

}  // namespace
