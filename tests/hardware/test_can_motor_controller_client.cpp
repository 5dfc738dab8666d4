// MotorControllerClient against the firmware model on an in-process bus: decoding, odometry,
// malformed frames, silence and bus-off detection, set-point encoding.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <cmath>
#include <deque>
#include <random>

#include "divsnav/hardware/motor_controller_client.h"
#include "divsnav/nav/wheel_odometry.h"
#include "divsnav_can.h"
#include "firmware_iface/model/firmware_model.h"

namespace {

using divsnav::firmware::FirmwareModel;
using divsnav::hw::CanFrame;
using divsnav::hw::MotorControllerClient;
using divsnav::hw::MotorControllerConfig;
using divsnav::hw::MotorControllerHealth;
using divsnav::hw::Status;

/// A CanBus whose other end is a FirmwareModel: write() delivers to the model, read() returns
/// what the model sent. Time is the model's (timestamps are model time).
class ModelBus final : public divsnav::hw::CanBus {
 public:
  explicit ModelBus(FirmwareModel& model) : model_(model) {}
  Status configure() override { return Status::kOk; }
  Status activate() override { return Status::kOk; }
  Status read(CanFrame& frame, int) override {
    if (!injected_.empty()) {
      frame = injected_.front();
      injected_.pop_front();
      return Status::kOk;
    }
    return model_.popTransmit(frame) ? Status::kOk : Status::kTimeout;
  }
  Status write(const CanFrame& frame) override {
    written_.push_back(frame);
    model_.receive(frame);
    return Status::kOk;
  }
  Status deactivate() override { return Status::kOk; }
  void cleanup() override {}
  const std::string& lastError() const override { return error_; }

  void inject(const CanFrame& frame) { injected_.push_back(frame); }
  std::deque<CanFrame> written_;

 private:
  FirmwareModel& model_;
  std::deque<CanFrame> injected_;
  std::string error_;
};

/// Runs \a seconds: set-point every 20 ms, firmware stepped 1 ms, client polled every 1 ms,
/// every encoder sample fed to \a odo.
void run(FirmwareModel& model, MotorControllerClient& client, divsnav::nav::WheelOdometry& odo,
         double left, double right, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds * 1000));
  for (int i = 0; i < steps; ++i) {
    if (i % 20 == 0) {
      ASSERT_EQ(client.tx.sendWheelVelocity({left, right}), Status::kOk);
    }
    model.step(0.001);
    while (client.rx.poll(0) == Status::kOk) {
    }
    divsnav::hw::EncoderSample s;
    while (client.rx.popEncoderSample(s))
      (void)odo.update(s.left_counts, s.right_counts);
  }
}

CanFrame frame(std::uint32_t command, std::uint8_t dlc, std::int64_t ts = 1) {
  CanFrame f;
  f.id = divsnav_can_id(DIVSNAV_CAN_DEFAULT_NODE_ID, command);
  f.dlc = dlc;
  f.timestamp_ns = ts;
  return f;
}

TEST(MotorControllerClient, EncoderReportsBecomeTheRightOdometry) {
  // GIVEN the firmware model with an ideal speed loop, the client and a 0.1 m / 0.4 m base
  divsnav::firmware::FirmwareModelConfig fw;
  fw.speed_loop_time_constant_s = 0.0;
  fw.max_accel_rad_s2 = 1000.0;
  FirmwareModel model(fw);
  ModelBus bus(model);
  MotorControllerClient client(bus, MotorControllerConfig{});
  divsnav::nav::WheelOdometry odo;
  // WHEN both wheels are commanded 3 rad/s; the first encoder sample (10 ms) is the
  // odometry's reference, so note the firmware's true angle there
  run(model, client, odo, 3.0, 3.0, 0.010);
  const double reference_rad = model.wheelAngle().left;
  // AND they keep going for 2 s (ending on an encoder sample)
  run(model, client, odo, 3.0, 3.0, 2.0);
  // THEN the odometry says 3 rad/s · 0.1 m · 2 s = 0.6 m straight ahead, equal to the
  // firmware's wheel travel since the reference up to the counts' resolution
  const double model_m = (model.wheelAngle().left - reference_rad) * 0.1;
  EXPECT_NEAR(model_m, 0.6, 1e-6);
  EXPECT_NEAR(odo.distance(), model_m, 2e-5);
  EXPECT_NEAR(odo.pose().y_m, 0.0, 1e-9);
  EXPECT_NEAR(client.rx.velocities().wheel_speed_radps.left, 3.0, 0.002);
  EXPECT_EQ(client.rx.health(model.timeNs()), MotorControllerHealth::kOk);
  EXPECT_EQ(client.rx.stats().encoder_positions, 201u);  // 10 ms … 2010 ms
  EXPECT_EQ(client.rx.stats().sample_gaps, 0u);
  EXPECT_EQ(client.rx.stats().wrong_dlc + client.rx.stats().unknown_id, 0u);
  EXPECT_EQ(client.rx.status().state, DIVSNAV_CAN_STATE_RUNNING);
}

TEST(MotorControllerClient, SetpointsAreEncodedAsTheProtocolSays) {
  FirmwareModel model;
  ModelBus bus(model);
  MotorControllerClient client(bus, MotorControllerConfig{});
  // WHEN 1.5 rad/s left and −0.25 rad/s right are sent
  ASSERT_EQ(client.tx.sendWheelVelocity({1.5, -0.25}), Status::kOk);
  ASSERT_EQ(client.tx.sendEstop(), Status::kOk);
  ASSERT_EQ(client.tx.sendCommandTimeout(300), Status::kOk);
  // THEN id 0x2D, DLC 4, bytes DC 05 06 FF; estop 0x22 DLC 0; timeout 0x2E 2C 01
  ASSERT_EQ(bus.written_.size(), 3u);
  EXPECT_EQ(bus.written_[0].id, 0x2Du);
  EXPECT_EQ(bus.written_[0].dlc, 4);
  EXPECT_EQ(bus.written_[0].data[0], 0xDC);
  EXPECT_EQ(bus.written_[0].data[1], 0x05);
  EXPECT_EQ(bus.written_[0].data[2], 0x06);
  EXPECT_EQ(bus.written_[0].data[3], 0xFF);
  EXPECT_EQ(bus.written_[1].id, 0x22u);
  EXPECT_EQ(bus.written_[1].dlc, 0);
  EXPECT_EQ(bus.written_[2].id, 0x2Eu);
  EXPECT_EQ(bus.written_[2].data[0], 0x2C);
  EXPECT_EQ(bus.written_[2].data[1], 0x01);
  // AND the firmware understood them
  EXPECT_EQ(model.state(), DIVSNAV_CAN_STATE_ESTOP);
  EXPECT_DOUBLE_EQ(model.commandTimeout(), 0.3);
}

TEST(MotorControllerClient, MalformedFramesAreCountedNeverDecoded) {
  FirmwareModel model;
  ModelBus bus(model);
  MotorControllerClient client(bus, MotorControllerConfig{});
  // GIVEN a heartbeat with DLC 7, encoder positions with DLC 9 (a lying DLC), an undefined
  // command, an extended frame and a frame of node 5
  bus.inject(frame(DIVSNAV_CAN_CMD_HEARTBEAT, 7));
  bus.inject(frame(DIVSNAV_CAN_CMD_ENCODER_POSITIONS, 9));
  bus.inject(frame(0x1F, 8));
  CanFrame ext = frame(DIVSNAV_CAN_CMD_HEARTBEAT, 8);
  ext.extended = true;
  bus.inject(ext);
  CanFrame other = frame(DIVSNAV_CAN_CMD_HEARTBEAT, 8);
  other.id = divsnav_can_id(5, DIVSNAV_CAN_CMD_HEARTBEAT);
  bus.inject(other);
  bus.inject(frame(DIVSNAV_CAN_CMD_ESTOP, 3));  // another commander, wrong length
  // WHEN the client polls them
  ASSERT_EQ(client.rx.poll(0), Status::kOk);
  // THEN each is counted in its class and none was taken as data
  EXPECT_EQ(client.rx.stats().wrong_dlc, 3u);
  EXPECT_EQ(client.rx.stats().unknown_id, 2u);
  EXPECT_EQ(client.rx.stats().other_nodes, 1u);
  EXPECT_EQ(client.rx.stats().heartbeats, 0u);
  EXPECT_EQ(client.rx.stats().encoder_positions, 0u);
  EXPECT_EQ(client.rx.health(1), MotorControllerHealth::kNeverHeard);
  divsnav::hw::EncoderSample s;
  EXPECT_FALSE(client.rx.popEncoderSample(s));
}

TEST(MotorControllerClient, SilenceIsDetectedWithinItsTimeout) {
  // GIVEN a healthy link
  FirmwareModel model;
  ModelBus bus(model);
  MotorControllerConfig config;
  MotorControllerClient client(bus, config);
  divsnav::nav::WheelOdometry odo;
  run(model, client, odo, 1.0, 1.0, 0.5);
  ASSERT_EQ(client.rx.health(model.timeNs()), MotorControllerHealth::kOk);
  // WHEN the encoders fail (heartbeats continue)
  model.setEncoderFault(true);
  const std::int64_t last_encoder = client.rx.lastEncoderNs();
  run(model, client, odo, 1.0, 1.0, 0.2);
  // THEN encoder silence is reported exactly when it exceeds 50 ms
  EXPECT_EQ(client.rx.health(last_encoder + config.encoder_timeout_ns),
            MotorControllerHealth::kFirmwareStopped);  // not yet stale, but firmware in FAULT
  EXPECT_EQ(client.rx.health(last_encoder + config.encoder_timeout_ns + 1),
            MotorControllerHealth::kEncoderLost);
  // AND when everything stops, heartbeat loss is reported after 300 ms
  const std::int64_t last_hb = client.rx.status().timestamp_ns;
  EXPECT_NE(client.rx.health(last_hb + config.heartbeat_timeout_ns),
            MotorControllerHealth::kHeartbeatLost);
  EXPECT_EQ(client.rx.health(last_hb + config.heartbeat_timeout_ns + 1),
            MotorControllerHealth::kHeartbeatLost);
}

TEST(MotorControllerClient, BusOffIsReportedUntilTrafficReturns) {
  FirmwareModel model;
  ModelBus bus(model);
  MotorControllerClient client(bus, MotorControllerConfig{});
  divsnav::nav::WheelOdometry odo;
  run(model, client, odo, 0.0, 0.0, 0.3);
  // GIVEN a bus-off error frame
  CanFrame err;
  err.error = true;
  err.id = CAN_ERR_BUSOFF;
  err.timestamp_ns = model.timeNs();
  bus.inject(err);
  ASSERT_EQ(client.rx.poll(0), Status::kOk);
  // THEN bus-off is the health, whatever else is fresh
  EXPECT_EQ(client.rx.health(model.timeNs()), MotorControllerHealth::kBusOff);
  EXPECT_EQ(client.rx.stats().error_frames, 1u);
  // WHEN the firmware is heard again  THEN the bus-off is over
  run(model, client, odo, 0.0, 0.0, 0.2);
  EXPECT_EQ(client.rx.health(model.timeNs()), MotorControllerHealth::kOk);
}

TEST(MotorControllerClient, LostAndUndrainedSamplesAreCounted) {
  FirmwareModel model;
  ModelBus bus(model);
  MotorControllerClient client(bus, MotorControllerConfig{});
  // GIVEN 0.5 s of reports (50 samples) polled without draining the 32-sample ring
  for (int i = 0; i < 500; ++i) {
    model.step(0.001);
    while (client.rx.poll(0) == Status::kOk) {
    }
  }
  EXPECT_EQ(client.rx.stats().samples_dropped, 50u - 32u);
  // AND a velocity report whose sample counter skips 3 values counts 3 lost samples
  CanFrame v = frame(DIVSNAV_CAN_CMD_ENCODER_VELOCITIES, 8, model.timeNs());
  v.data[4] = static_cast<std::uint8_t>(client.rx.velocities().sample_counter + 4);
  bus.inject(v);
  ASSERT_EQ(client.rx.poll(0), Status::kOk);
  EXPECT_EQ(client.rx.stats().sample_gaps, 3u);
}

TEST(MotorControllerClient, AnotherCommandersSetpointIsObserved) {
  FirmwareModel model;
  ModelBus bus(model);
  MotorControllerClient client(bus, MotorControllerConfig{});
  // GIVEN a joystick's SET_WHEEL_VELOCITY on the bus
  divsnav_can_set_wheel_velocity m{0.75f, -0.5f};
  CanFrame f = frame(DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY, 0, 42);
  f.dlc = divsnav_can_pack_set_wheel_velocity(&m, f.data.data());
  bus.inject(f);
  ASSERT_EQ(client.rx.poll(0), Status::kOk);
  // THEN the client reports it for the teach recording
  EXPECT_DOUBLE_EQ(client.rx.observedSetpoint().wheel_speed_radps.left, 0.75);
  EXPECT_DOUBLE_EQ(client.rx.observedSetpoint().wheel_speed_radps.right, -0.5);
  EXPECT_EQ(client.rx.observedSetpoint().timestamp_ns, 42);
  EXPECT_EQ(client.rx.stats().observed_setpoints, 1u);
}

TEST(MotorControllerClient, RandomFramesAreAllAccountedFor) {
  // GIVEN 100 000 random frames: any 11-bit id of nodes 0 … 3, any DLC, random bytes, some
  // extended and error frames
  FirmwareModel model;
  ModelBus bus(model);
  MotorControllerClient client(bus, MotorControllerConfig{});
  std::mt19937 rng(99);
  std::uint64_t valid_host_commands = 0;
  constexpr int kFrames = 100000;
  for (int i = 0; i < kFrames; ++i) {
    CanFrame f;
    f.id = rng() % 0x80;
    f.dlc = static_cast<std::uint8_t>(rng() % 9);
    for (auto& b : f.data)
      b = static_cast<std::uint8_t>(rng());
    f.extended = rng() % 50 == 0;
    f.error = !f.extended && rng() % 50 == 0;
    f.timestamp_ns = i + 1;
    const std::uint32_t cmd = divsnav_can_command_of(f.id);
    if (!f.extended && !f.error && divsnav_can_node_of(f.id) == DIVSNAV_CAN_DEFAULT_NODE_ID &&
        divsnav_can_dlc_of(cmd) == f.dlc &&
        (cmd == DIVSNAV_CAN_CMD_ESTOP || cmd == DIVSNAV_CAN_CMD_CLEAR_ERRORS ||
         cmd == DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT || cmd == DIVSNAV_CAN_CMD_SET_LIMITS)) {
      ++valid_host_commands;  // other commanders' traffic: legitimate, nothing to count
    }
    // WHEN the client handles each
    client.rx.handle(f);
    divsnav::hw::EncoderSample s;
    while (client.rx.popEncoderSample(s)) {
    }
  }
  // THEN every frame landed in exactly one counter, and nothing crashed
  const auto& st = client.rx.stats();
  EXPECT_EQ(st.heartbeats + st.encoder_positions + st.encoder_velocities + st.observed_setpoints +
                st.wrong_dlc + st.unknown_id + st.other_nodes + st.error_frames +
                valid_host_commands,
            static_cast<std::uint64_t>(kFrames));
  EXPECT_GT(st.wrong_dlc, 0u);
  EXPECT_GT(st.heartbeats, 0u);
}

}  // namespace
