// The firmware model: speed loop, acceleration limit, deadman, estop, reports, bad frames.
#include "firmware_iface/model/firmware_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using divsnav::firmware::EncoderSource;
using divsnav::firmware::FirmwareModel;
using divsnav::firmware::FirmwareModelConfig;
using divsnav::hw::CanFrame;

constexpr std::uint32_t kNode = DIVSNAV_CAN_DEFAULT_NODE_ID;

CanFrame frameOf(std::uint32_t command, std::uint8_t dlc, const std::uint8_t* data = nullptr) {
  CanFrame f;
  f.id = divsnav_can_id(kNode, command);
  f.dlc = dlc;
  if (data != nullptr)
    std::copy(data, data + dlc, f.data.begin());
  return f;
}

CanFrame setpoint(float left, float right) {
  divsnav_can_set_wheel_velocity m{left, right};
  std::uint8_t d[8];
  const std::uint8_t dlc = divsnav_can_pack_set_wheel_velocity(&m, d);
  return frameOf(DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY, dlc, d);
}

std::vector<CanFrame> drain(FirmwareModel& model) {
  std::vector<CanFrame> out;
  CanFrame f;
  while (model.popTransmit(f))
    out.push_back(f);
  return out;
}

std::vector<divsnav_can_heartbeat> heartbeats(const std::vector<CanFrame>& frames) {
  std::vector<divsnav_can_heartbeat> out;
  for (const auto& f : frames) {
    divsnav_can_heartbeat hb{};
    if (f.id == divsnav_can_id(kNode, DIVSNAV_CAN_CMD_HEARTBEAT) &&
        divsnav_can_unpack_heartbeat(&hb, f.data.data(), f.dlc)) {
      out.push_back(hb);
    }
  }
  return out;
}

/// Runs \a seconds of model time in 1 ms steps, re-sending \a left/\a right every 50 ms.
std::vector<CanFrame> drive(FirmwareModel& model, float left, float right, double seconds) {
  std::vector<CanFrame> all;
  const int steps = static_cast<int>(std::lround(seconds * 1000));
  for (int i = 0; i < steps; ++i) {
    if (i % 50 == 0)
      model.receive(setpoint(left, right));
    model.step(0.001);
    for (auto& f : drain(model))
      all.push_back(f);
  }
  return all;
}

TEST(FirmwareModel, SpeedLoopConvergesToTheSetpoint) {
  // GIVEN the default model
  FirmwareModel model;
  // WHEN 4 rad/s left and -2 rad/s right are commanded for 2 s
  (void)drive(model, 4.0f, -2.0f, 2.0);
  // THEN the wheels turn at the set-points and the state is RUNNING
  EXPECT_NEAR(model.wheelVelocity().left, 4.0, 1e-3);
  EXPECT_NEAR(model.wheelVelocity().right, -2.0, 1e-3);
  EXPECT_EQ(model.state(), DIVSNAV_CAN_STATE_RUNNING);
  EXPECT_EQ(model.errorBits(), 0u);
}

TEST(FirmwareModel, AccelerationLimitIsRespectedByTheWheel) {
  // GIVEN max acceleration 20 rad/s² and a first-order lag of 50 ms
  FirmwareModelConfig config;
  config.max_accel_rad_s2 = 20.0;
  FirmwareModel model(config);
  // WHEN a 10 rad/s step is commanded
  double previous = 0.0;
  double max_accel = 0.0;
  double time_to_90 = -1.0;
  for (int i = 1; i <= 1500; ++i) {
    if (i % 50 == 1)
      model.receive(setpoint(10.0f, -10.0f));
    model.step(0.001);
    const double v = model.wheelVelocity().left;
    max_accel = std::max(max_accel, std::abs(v - previous) / 0.001);
    EXPECT_NEAR(model.wheelVelocity().right, -v, 1e-12);
    previous = v;
    if (time_to_90 < 0 && v >= 9.0)
      time_to_90 = i * 0.001;
    (void)drain(model);
  }
  // THEN the wheel never accelerates faster than the limit (the ramp alone takes 0.45 s to
  // reach 9 rad/s, the lag adds about 50 ms) and it does reach the set-point
  EXPECT_LE(max_accel, 20.0 * 1.0001);
  EXPECT_GT(max_accel, 19.0);
  EXPECT_NEAR(time_to_90, 0.45 + 0.05, 0.01);
  EXPECT_NEAR(model.wheelVelocity().left, 10.0, 1e-3);
}

TEST(FirmwareModel, DeadmanStopsTheWheelsAfterTheTimeout) {
  // GIVEN a wheel running at 2 rad/s with a 200 ms deadman
  FirmwareModel model;
  (void)drive(model, 2.0f, 2.0f, 1.0);
  ASSERT_NEAR(model.wheelVelocity().left, 2.0, 1e-3);
  // WHEN set-points stop arriving (the last one was sent 50 ms before the end of drive())
  std::vector<CanFrame> frames;
  double stopped_reference_at = -1.0;
  for (int i = 1; i <= 1000; ++i) {
    model.step(0.001);
    if (stopped_reference_at < 0 && model.reference().left < 2.0)
      stopped_reference_at = i * 1e-3;
    for (auto& f : drain(model))
      frames.push_back(f);
  }
  // THEN the reference starts ramping down when 200 ms have passed since the last set-point
  // (i.e. 150 ms into this silence), the wheels reach zero, and the heartbeat says so
  EXPECT_NEAR(stopped_reference_at, 0.150, 0.002);
  EXPECT_NEAR(model.wheelVelocity().left, 0.0, 1e-6);
  EXPECT_NEAR(model.wheelVelocity().right, 0.0, 1e-6);
  const auto hbs = heartbeats(frames);
  ASSERT_FALSE(hbs.empty());
  EXPECT_EQ(hbs.back().state, DIVSNAV_CAN_STATE_IDLE);
  EXPECT_TRUE(hbs.back().error_bits & DIVSNAV_CAN_ERROR_COMMAND_TIMEOUT);
  EXPECT_EQ(hbs.back().command_age_ms, 65535);
  // AND a new set-point resumes motion (the deadman does not latch)
  (void)drive(model, 1.0f, 1.0f, 1.0);
  EXPECT_NEAR(model.wheelVelocity().left, 1.0, 1e-3);
  EXPECT_EQ(model.state(), DIVSNAV_CAN_STATE_RUNNING);
}

TEST(FirmwareModel, CommandTimeoutIsConfigurableWithinItsRange) {
  FirmwareModel model;
  // GIVEN a deadman of 500 ms set over CAN, and an out-of-range request that must be refused
  std::uint8_t d[8];
  divsnav_can_set_command_timeout t{500};
  model.receive(
      frameOf(DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT, divsnav_can_pack_set_command_timeout(&t, d), d));
  EXPECT_DOUBLE_EQ(model.commandTimeout(), 0.5);
  divsnav_can_set_command_timeout off{0};
  model.receive(frameOf(DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT,
                        divsnav_can_pack_set_command_timeout(&off, d), d));
  EXPECT_DOUBLE_EQ(model.commandTimeout(), 0.5);
  EXPECT_TRUE(model.errorBits() & DIVSNAV_CAN_ERROR_CONFIG_REJECTED);
  // WHEN one set-point arrives and then silence
  model.receive(setpoint(1.0f, 1.0f));
  model.step(0.499);
  // THEN the motion continues up to 500 ms and stops being commanded after it
  EXPECT_EQ(model.state(), DIVSNAV_CAN_STATE_RUNNING);
  model.step(0.002);
  EXPECT_EQ(model.state(), DIVSNAV_CAN_STATE_IDLE);
}

TEST(FirmwareModel, EstopLatchesUntilClearErrors) {
  // GIVEN wheels at 5 rad/s
  FirmwareModel model;
  (void)drive(model, 5.0f, 5.0f, 1.0);
  // WHEN ESTOP arrives and set-points keep coming
  model.receive(frameOf(DIVSNAV_CAN_CMD_ESTOP, 0));
  (void)drive(model, 5.0f, 5.0f, 0.5);
  // THEN the wheels stopped (50 ms ramp at 100 rad/s², then the 50 ms lag decays) and the
  // state is ESTOP
  EXPECT_NEAR(model.wheelVelocity().left, 0.0, 1e-3);
  EXPECT_EQ(model.state(), DIVSNAV_CAN_STATE_ESTOP);
  EXPECT_TRUE(model.errorBits() & DIVSNAV_CAN_ERROR_ESTOP);
  // AND only CLEAR_ERRORS lets set-points move the wheels again
  model.receive(frameOf(DIVSNAV_CAN_CMD_CLEAR_ERRORS, 0));
  EXPECT_EQ(model.errorBits(), 0u);
  (void)drive(model, 3.0f, 3.0f, 1.0);
  EXPECT_NEAR(model.wheelVelocity().left, 3.0, 1e-3);
}

TEST(FirmwareModel, ReportsEncodersAt100HzAndHeartbeatsAt10Hz) {
  // GIVEN the default model WHEN 1 s passes at a constant 2 rad/s after spin-up
  FirmwareModel model;
  (void)drive(model, 2.0f, 1.0f, 1.0);
  const double left_before = model.wheelAngle().left;
  const auto frames = drive(model, 2.0f, 1.0f, 1.0);
  int positions = 0;
  int velocities = 0;
  divsnav_can_encoder_positions last{};
  divsnav_can_encoder_velocities last_v{};
  std::int64_t previous_ts = -1;
  for (const auto& f : frames) {
    EXPECT_GE(f.timestamp_ns, previous_ts);
    previous_ts = f.timestamp_ns;
    if (divsnav_can_command_of(f.id) == DIVSNAV_CAN_CMD_ENCODER_POSITIONS) {
      ASSERT_TRUE(divsnav_can_unpack_encoder_positions(&last, f.data.data(), f.dlc));
      ++positions;
    } else if (divsnav_can_command_of(f.id) == DIVSNAV_CAN_CMD_ENCODER_VELOCITIES) {
      ASSERT_TRUE(divsnav_can_unpack_encoder_velocities(&last_v, f.data.data(), f.dlc));
      ++velocities;
    }
  }
  // THEN 100 position and 100 velocity frames, 10 heartbeats
  EXPECT_EQ(positions, 100);
  EXPECT_EQ(velocities, 100);
  EXPECT_EQ(heartbeats(frames).size(), 10u);
  // AND the left wheel turned 2 rad, and the last report matches the model's angle and speed
  EXPECT_NEAR(model.wheelAngle().left - left_before, 2.0, 1e-3);
  EXPECT_NEAR(divsnav_can_counts_to_rad(last.left_counts), model.wheelAngle().left, 1e-3);
  EXPECT_NEAR(divsnav_can_counts_to_rad(last.right_counts), model.wheelAngle().right, 1e-3);
  EXPECT_NEAR(static_cast<double>(last_v.left_rad_s), 2.0, 2e-3);
  EXPECT_NEAR(static_cast<double>(last_v.right_rad_s), 1.0, 2e-3);
}

TEST(FirmwareModel, FirstHeartbeatSaysBootThenIdle) {
  FirmwareModel model;
  model.step(0.25);
  const auto hbs = heartbeats(drain(model));
  ASSERT_EQ(hbs.size(), 3u);  // at 1 ms (BOOT), then on the 100 ms grid: 100 ms, 200 ms
  EXPECT_EQ(hbs[0].state, DIVSNAV_CAN_STATE_BOOT);
  EXPECT_EQ(hbs[1].state, DIVSNAV_CAN_STATE_IDLE);
  EXPECT_EQ(hbs[1].alive_counter, static_cast<std::uint8_t>(hbs[0].alive_counter + 1));
}

TEST(FirmwareModel, MalformedFramesAreCountedAndIgnored) {
  FirmwareModel model;
  // GIVEN a set-point with DLC 3, an unknown command, and a set-point for another node
  CanFrame bad = setpoint(5.0f, 5.0f);
  bad.dlc = 3;
  model.receive(bad);
  model.receive(frameOf(0x1F, 8));
  CanFrame other = setpoint(5.0f, 5.0f);
  other.id = divsnav_can_id(kNode + 1, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY);
  model.receive(other);
  model.step(0.5);
  // THEN none of them moved the wheels, and each is counted where it belongs
  EXPECT_EQ(model.wheelVelocity().left, 0.0);
  EXPECT_EQ(model.stats().bad_dlc, 1u);
  EXPECT_EQ(model.stats().unknown_command, 1u);
  EXPECT_EQ(model.stats().frames_ignored, 1u);
  EXPECT_TRUE(model.errorBits() & DIVSNAV_CAN_ERROR_BAD_FRAME);
}

TEST(FirmwareModel, OverspeedSetpointsAreClampedToTheLimitsSetOverCan) {
  FirmwareModel model;
  std::uint8_t d[8];
  divsnav_can_set_limits lim{3.0f, 50.0f};
  model.receive(frameOf(DIVSNAV_CAN_CMD_SET_LIMITS, divsnav_can_pack_set_limits(&lim, d), d));
  (void)drive(model, 10.0f, -10.0f, 1.0);
  EXPECT_NEAR(model.wheelVelocity().left, 3.0, 1e-3);
  EXPECT_NEAR(model.wheelVelocity().right, -3.0, 1e-3);
  EXPECT_TRUE(model.errorBits() & DIVSNAV_CAN_ERROR_OVERSPEED);
}

TEST(FirmwareModel, EncoderFaultStopsTheWheelsAndTheReports) {
  FirmwareModel model;
  (void)drive(model, 2.0f, 2.0f, 1.0);
  model.setEncoderFault(true);
  const auto frames = drive(model, 2.0f, 2.0f, 1.0);
  for (const auto& f : frames) {
    EXPECT_EQ(divsnav_can_command_of(f.id), static_cast<std::uint32_t>(DIVSNAV_CAN_CMD_HEARTBEAT));
  }
  EXPECT_EQ(heartbeats(frames).back().state, DIVSNAV_CAN_STATE_FAULT);
  EXPECT_NEAR(model.wheelVelocity().left, 0.0, 1e-3);
}

TEST(FirmwareModel, AnUndrainedTransmitQueueDropsAndCounts) {
  // GIVEN a model whose frames nobody takes WHEN 1 s passes (100 × 2 encoder frames and 11
  // heartbeats: the BOOT one at 1 ms, then at 100, 200, … 1000 ms = 211 frames)
  FirmwareModel model;
  model.step(1.0);
  // THEN the queue holds its 64 oldest frames and the other 147 are counted as dropped
  EXPECT_EQ(drain(model).size(), FirmwareModel::kTxQueueCapacity);
  EXPECT_EQ(model.stats().tx_dropped, 211u - FirmwareModel::kTxQueueCapacity);
}

TEST(FirmwareModel, StepSizeDoesNotChangeTheResult) {
  // GIVEN two models fed the same set-points
  FirmwareModel a;
  FirmwareModel b;
  std::vector<CanFrame> fa;
  std::vector<CanFrame> fb;
  // WHEN one is stepped in 10 ms and the other in 1 ms and 0.25 ms steps
  for (int i = 0; i < 100; ++i) {
    a.receive(setpoint(1.0f + 0.01f * static_cast<float>(i), 0.5f));
    b.receive(setpoint(1.0f + 0.01f * static_cast<float>(i), 0.5f));
    a.step(0.010);
    for (int k = 0; k < 5; ++k)
      b.step(0.001);
    for (int k = 0; k < 20; ++k)
      b.step(0.00025);
    for (auto& f : drain(a))
      fa.push_back(f);
    for (auto& f : drain(b))
      fb.push_back(f);
  }
  // THEN the transmitted frames are identical, byte for byte and in time
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa[i].id, fb[i].id);
    EXPECT_EQ(fa[i].data, fb[i].data);
    EXPECT_EQ(fa[i].timestamp_ns, fb[i].timestamp_ns);
  }
}

TEST(FirmwareModel, ExternalWheelAnglesAreReportedAndWrapModulo2To32) {
  // GIVEN a simulator owning the true wheel angles, starting just below the int32 limit
  FirmwareModel model;
  model.setEncoderSource(EncoderSource::kExternal);
  const double near_limit_rad = 2147483000 * DIVSNAV_CAN_POSITION_RAD_PER_COUNT;
  model.setTrueWheelAngles({near_limit_rad, -1.0});
  model.step(0.01);
  (void)drain(model);
  // WHEN the left wheel turns 0.1 rad further (1000 counts: past 2^31 − 1)
  model.setTrueWheelAngles({near_limit_rad + 0.1, -1.0});
  model.step(0.01);
  divsnav_can_encoder_positions p{};
  for (const auto& f : drain(model)) {
    if (divsnav_can_command_of(f.id) == DIVSNAV_CAN_CMD_ENCODER_POSITIONS) {
      ASSERT_TRUE(divsnav_can_unpack_encoder_positions(&p, f.data.data(), f.dlc));
    }
  }
  // THEN the counts wrapped: 2147484000 − 2^32 = −2147483296; right stays at −10000
  EXPECT_EQ(p.left_counts, -2147483296);
  EXPECT_EQ(p.right_counts, -10000);
}

TEST(FirmwareModel, RebootRestartsEncoderCounts) {
  FirmwareModel model;
  (void)drive(model, 2.0f, 2.0f, 1.0);
  ASSERT_GT(model.wheelAngle().left, 1.0);
  model.reboot();
  model.step(0.002);
  const auto frames = drain(model);
  const auto hbs = heartbeats(frames);
  ASSERT_FALSE(hbs.empty());
  EXPECT_EQ(hbs.front().state, DIVSNAV_CAN_STATE_BOOT);
  EXPECT_NEAR(model.wheelAngle().left, 0.0, 1e-9);
}

}  // namespace

namespace {

TEST(FirmwareModelFuzz, RandomFramesNeverBreakTheInvariants) {
  // GIVEN a model fed 100 000 random frames (ids around its node, any DLC, random bytes,
  // some error/extended flags) interleaved with steps
  FirmwareModel model;
  std::mt19937 rng(12345);
  std::uint64_t addressed = 0;
  for (int i = 0; i < 100000; ++i) {
    CanFrame f;
    f.id = rng() % 0x80;  // nodes 0 … 3, every command
    f.dlc = static_cast<std::uint8_t>(rng() % 9);
    for (auto& b : f.data)
      b = static_cast<std::uint8_t>(rng());
    f.extended = rng() % 50 == 0;
    f.error = rng() % 50 == 0;
    if (!f.extended && !f.error && divsnav_can_node_of(f.id) == kNode)
      ++addressed;
    model.receive(f);
    if (i % 10 == 0)
      model.step(0.001);
    (void)drain(model);
    // THEN the wheels never exceed the velocity limit the model has now (SET_LIMITS frames
    // change it: at most 65.535 rad/s) and every value stays finite
    ASSERT_TRUE(std::isfinite(model.wheelVelocity().left));
    ASSERT_TRUE(std::isfinite(model.wheelAngle().right));
    ASSERT_LE(std::abs(model.setpoint().left), 65.536);
    ASSERT_LE(model.state(), DIVSNAV_CAN_STATE_FAULT);
  }
  // AND every frame is accounted for
  EXPECT_EQ(model.stats().frames_received, addressed);
  EXPECT_EQ(model.stats().frames_received + model.stats().frames_ignored, 100000u);
}

}  // namespace
