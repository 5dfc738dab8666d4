// The virtual Yamabico: the sim CAN bus lifecycle, kinematics through the firmware model,
// and odometry that drifts the way the configured errors say it must.
#include <gtest/gtest.h>

#include <cmath>

#include "divsnav/hardware/motor_controller_client.h"
#include "divsnav/hardware/odometry_receiver.h"
#include "divsnav/hardware/wheel_command_sender.h"
#include "divsnav/nav/diff_drive.h"
#include "divsnav/nav/odometry_history.h"
#include "divsnav/nav/wheel_odometry.h"
#include "divsnav/sim/robot_model.h"
#include "divsnav/sim/sim_can_bus.h"
#include "divsnav_can.h"

namespace divsnav::sim {
namespace {

hw::CanFrame setpoint(double left_radps, double right_radps) {
  divsnav_can_set_wheel_velocity m{static_cast<float>(left_radps), static_cast<float>(right_radps)};
  hw::CanFrame frame;
  frame.id = divsnav_can_id(DIVSNAV_CAN_DEFAULT_NODE_ID, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY);
  frame.dlc = divsnav_can_pack_set_wheel_velocity(&m, frame.data.data());
  return frame;
}

TEST(SimCanBus, FollowsTheLifecycle) {
  // GIVEN an unconfigured bus
  SimCanBus bus;
  hw::CanFrame frame;
  // THEN reads and writes are refused until it is active
  EXPECT_EQ(bus.write(setpoint(1, 1)), hw::Status::kError);
  EXPECT_EQ(bus.read(frame, 0), hw::Status::kError);
  ASSERT_EQ(bus.configure(), hw::Status::kOk);
  EXPECT_EQ(bus.configure(), hw::Status::kError);
  EXPECT_EQ(bus.write(setpoint(1, 1)), hw::Status::kError);
  ASSERT_EQ(bus.activate(), hw::Status::kOk);
  // WHEN active THEN frames pass both ways, and an empty bus times out at once
  EXPECT_EQ(bus.read(frame, 100), hw::Status::kTimeout);
  ASSERT_EQ(bus.write(setpoint(1, 2)), hw::Status::kOk);
  hw::CanFrame to_firmware;
  ASSERT_TRUE(bus.popFromHost(to_firmware));
  EXPECT_EQ(to_firmware.id, setpoint(1, 2).id);
  EXPECT_FALSE(bus.popFromHost(to_firmware));
  bus.pushToHost(to_firmware);
  EXPECT_EQ(bus.read(frame, 0), hw::Status::kOk);
  // AND a DLC above 8 is an error
  hw::CanFrame bad = setpoint(0, 0);
  bad.dlc = 9;
  EXPECT_EQ(bus.write(bad), hw::Status::kError);
  // AND frames sent to an inactive host are dropped and counted
  ASSERT_EQ(bus.deactivate(), hw::Status::kOk);
  bus.pushToHost(to_firmware);
  EXPECT_EQ(bus.dropped(), 1u);
}

/// Drives a robot with constant wheel set-points, the host side reading the encoder frames
/// into odometry with the daemon's own classes (hw::MotorControllerClient, nav::WheelOdometry).
struct Drive {
  SimCanBus bus;
  VirtualRobot robot;
  hw::MotorControllerClient client;
  nav::WheelOdometry odometry;
  explicit Drive(const RobotConfig& config)
      : robot(config, firmware::FirmwareModelConfig{}, &bus),
        client(bus, hw::MotorControllerConfig{}),
        odometry(nav::WheelOdometryConfig{config.geometry}) {
    EXPECT_EQ(bus.configure(), hw::Status::kOk);
    EXPECT_EQ(bus.activate(), hw::Status::kOk);
  }
  void run(double seconds, double left_radps, double right_radps, bool send = true) {
    const int ticks = static_cast<int>(std::lround(seconds / 0.01));
    for (int i = 0; i < ticks; ++i) {
      if (send) {
        EXPECT_EQ(client.tx.sendWheelVelocity({left_radps, right_radps}), hw::Status::kOk);
      }
      robot.step(0.01);
      while (client.rx.poll(0) == hw::Status::kOk) {
      }
      hw::EncoderSample sample;
      while (client.rx.popEncoderSample(sample)) {
        (void)odometry.update(sample.left_counts, sample.right_counts);
      }
    }
  }
};

TEST(VirtualRobot, DrivesStraightAndOdometryAgreesWhenNothingIsWrong) {
  // GIVEN an ideal robot (r = 0.1 m) WHEN both wheels are commanded 3 rad/s (0.3 m/s) for 5 s
  Drive drive(RobotConfig{});
  drive.run(5.0, 3.0, 3.0);
  // THEN it went straight ahead about 1.5 m, less the ramp-up (20 rad/s², 50 ms lag)
  const msg::Pose2& pose = drive.robot.pose();
  EXPECT_GT(pose.x_m, 1.44);
  EXPECT_LT(pose.x_m, 1.49);
  EXPECT_NEAR(pose.y_m, 0.0, 1e-9);
  EXPECT_NEAR(pose.theta_rad, 0.0, 1e-9);
  // AND the odometry agrees to the encoder resolution (and the last 10 ms report period)
  EXPECT_GT(drive.client.rx.stats().encoder_positions, 400u);
  EXPECT_GT(drive.client.rx.stats().heartbeats, 40u);
  EXPECT_NEAR(drive.odometry.distance(), drive.robot.groundDistance_m(), 0.004);
  EXPECT_NEAR(drive.odometry.pose().theta_rad, 0.0, 1e-3);
}

TEST(DriveBaseLink, CommandsBecomeSetpointsAndEncodersBecomeOdometryInTheHistory) {
  // GIVEN the host's two roles on the simulated robot's bus, as the daemon holds them
  SimCanBus bus;
  VirtualRobot robot(RobotConfig{}, firmware::FirmwareModelConfig{}, &bus);
  ASSERT_EQ(bus.configure(), hw::Status::kOk);
  ASSERT_EQ(bus.activate(), hw::Status::kOk);
  const msg::RobotGeometry geometry;  // 0.1 m wheels, 0.4 m track
  hw::OdometryReceiver receiver(bus, hw::MotorControllerConfig{},
                                nav::WheelOdometryConfig{geometry});
  hw::WheelCommandSender sender(bus, hw::MotorControllerConfig{}, geometry);
  nav::OdometryHistory history;
  ASSERT_FALSE(history.configure(256, 20'000'000).has_value());
  // WHEN 0.3 m/s with a 0.1 rad/s left turn is commanded at 100 Hz for 3 s
  std::size_t produced = 0;
  for (int i = 0; i < 300; ++i) {
    const msg::VelocityCommand command{robot.timeNs(), msg::Twist{0.3, 0.1},
                                       msg::CommandSource::kReplay};
    ASSERT_EQ(sender.send(command, robot.timeNs()), hw::Status::kOk);
    robot.step(0.01);
    produced += receiver.poll(0, &history);
  }
  // THEN the set-point is the inverse kinematics: (0.3 ∓ 0.2·0.1) / 0.1 rad/s
  EXPECT_DOUBLE_EQ(sender.lastSetpoint().wheel_speed_radps.left, (0.3 - 0.02) / 0.1);
  EXPECT_DOUBLE_EQ(sender.lastSetpoint().wheel_speed_radps.right, (0.3 + 0.02) / 0.1);
  EXPECT_EQ(sender.lastSetpoint().timestamp_ns, robot.timeNs() - 10'000'000);
  // AND every encoder report became one odometry sample, in the history, agreeing with the
  // true travel and turn (an ideal robot)
  EXPECT_EQ(receiver.samples(), produced);
  EXPECT_GT(produced, 290u);
  EXPECT_EQ(history.newest().timestamp_ns, receiver.latest().timestamp_ns);
  EXPECT_NEAR(receiver.latest().distance_m, robot.groundDistance_m(), 0.004);
  EXPECT_NEAR(receiver.latest().pose.theta_rad, robot.pose().theta_rad, 2e-3);
  EXPECT_EQ(receiver.health(robot.timeNs()), hw::MotorControllerHealth::kOk);
  // AND the history answers between two samples with a value between theirs
  const std::int64_t t = history.newest().timestamp_ns - 15'000'000;
  const nav::OdometryLookup at = history.at(t);
  ASSERT_TRUE(at.valid());
  EXPECT_LT(at.odometry.distance_m, history.newest().distance_m);
  EXPECT_GT(at.odometry.distance_m, history.at(t - 10'000'000).odometry.distance_m);
}

TEST(VirtualRobot, LargerWheelsTravelFurtherThanOdometryBelieves) {
  // GIVEN wheels 2 % larger than nominal
  RobotConfig config;
  config.left_radius_error = 0.02;
  config.right_radius_error = 0.02;
  Drive drive(config);
  drive.run(5.0, 3.0, 3.0);
  // THEN the ground distance is 2 % more than the odometry distance
  EXPECT_NEAR(drive.robot.groundDistance_m() / drive.odometry.distance(), 1.02, 0.003);
}

TEST(VirtualRobot, UnequalWheelsCurveWhileOdometryThinksItGoesStraight) {
  // GIVEN a right wheel 1 % larger WHEN both are commanded 3 rad/s for 5 s
  RobotConfig config;
  config.right_radius_error = 0.01;
  Drive drive(config);
  drive.run(5.0, 3.0, 3.0);
  // THEN the robot turned left by (0.003 m/s / 0.4 m) · ~4.9 s ≈ 0.037 rad …
  EXPECT_NEAR(drive.robot.pose().theta_rad, 0.0075 * 4.9, 0.003);
  EXPECT_GT(drive.robot.pose().y_m, 0.01);
  // … while the odometry, using the nominal radius, believes it went straight
  EXPECT_NEAR(drive.odometry.pose().theta_rad, 0.0, 1e-3);
}

TEST(VirtualRobot, SlipMakesOdometryOverestimateAndIsSeeded) {
  // GIVEN 3 % slip on both wheels
  RobotConfig config;
  config.slip_sigma = 0.03;
  config.seed = 7;
  Drive a(config), b(config);
  a.run(5.0, 3.0, 3.0);
  b.run(5.0, 3.0, 3.0);
  // THEN the wheels turned further than the ground moved (slip only loses ground speed)
  EXPECT_GT(a.odometry.distance(), a.robot.groundDistance_m() + 0.01);
  // AND the same seed gives the same trajectory
  EXPECT_EQ(a.robot.pose().x_m, b.robot.pose().x_m);
  EXPECT_EQ(a.robot.pose().theta_rad, b.robot.pose().theta_rad);
  // AND another seed another one
  config.seed = 8;
  Drive c(config);
  c.run(5.0, 3.0, 3.0);
  EXPECT_NE(a.robot.pose().theta_rad, c.robot.pose().theta_rad);
}

TEST(VirtualRobot, DeadmanStopsTheWheelsWhenCommandsStop) {
  // GIVEN a robot driving at 0.3 m/s
  Drive drive(RobotConfig{});
  drive.run(1.0, 3.0, 3.0);
  // WHEN the host stops sending set-points (0.2 s deadman, 20 rad/s² ramp)
  drive.run(0.8, 0.0, 0.0, false);
  const double x = drive.robot.pose().x_m;
  drive.run(1.0, 0.0, 0.0, false);
  // THEN the robot stood still after well under a second
  EXPECT_NEAR(drive.robot.pose().x_m, x, 1e-6);
  EXPECT_NE(drive.robot.firmware().errorBits() & DIVSNAV_CAN_ERROR_COMMAND_TIMEOUT, 0u);
}

TEST(RobotConfig, RejectsImpossibleValues) {
  RobotConfig config;
  EXPECT_FALSE(config.validate());
  config.geometry.left_wheel_radius_m = 0.0;
  EXPECT_TRUE(config.validate());
  config = RobotConfig{};
  config.encoder_counts_per_rev = 1;
  EXPECT_TRUE(config.validate());
}

}  // namespace
}  // namespace divsnav::sim
