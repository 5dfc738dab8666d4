// divsnav_can.h: identifiers, hand-computed byte layouts, round trips, saturation, DLC checks.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "divsnav_can.h"

namespace {

using Bytes = std::array<std::uint8_t, 8>;

TEST(CanProtocolIds, FollowOdriveCanSimpleLayout) {
  // GIVEN node 1 and node 63  WHEN ids are composed  THEN id = node << 5 | command
  EXPECT_EQ(divsnav_can_id(1, DIVSNAV_CAN_CMD_HEARTBEAT), 0x021u);
  EXPECT_EQ(divsnav_can_id(1, DIVSNAV_CAN_CMD_CLEAR_ERRORS), 0x038u);
  EXPECT_EQ(divsnav_can_id(63, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY), 0x7EDu);
  // AND the parts come back out
  EXPECT_EQ(divsnav_can_node_of(0x7EDu), 63u);
  EXPECT_EQ(divsnav_can_command_of(0x7EDu), 0x0Du);
  // AND out-of-range node ids cannot leak into the 11-bit space
  EXPECT_LE(divsnav_can_id(200, 31), 0x7FFu);
}

TEST(CanProtocolIds, UnknownCommandsHaveNoDlc) {
  EXPECT_EQ(divsnav_can_dlc_of(0x00), -1);
  EXPECT_EQ(divsnav_can_dlc_of(0x1F), -1);
  EXPECT_EQ(divsnav_can_dlc_of(DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY), 4);
}

TEST(CanProtocolLayout, HeartbeatBytesAreLittleEndian) {
  // GIVEN error bits 0x12345678, state RUNNING, counter 0xAB, age 0x0102 ms
  divsnav_can_heartbeat m{0x12345678u, DIVSNAV_CAN_STATE_RUNNING, 0xAB, 0x0102};
  Bytes d{};
  // WHEN packed
  ASSERT_EQ(divsnav_can_pack_heartbeat(&m, d.data()), 8);
  // THEN the bytes are as computed by hand
  const Bytes expected{0x78, 0x56, 0x34, 0x12, 0x02, 0xAB, 0x02, 0x01};
  EXPECT_EQ(d, expected);
}

TEST(CanProtocolLayout, EncoderPositionsAreTwosComplementCounts) {
  // GIVEN left = -1 count and right = 0x01020304 counts
  divsnav_can_encoder_positions m{-1, 0x01020304};
  Bytes d{};
  ASSERT_EQ(divsnav_can_pack_encoder_positions(&m, d.data()), 8);
  const Bytes expected{0xFF, 0xFF, 0xFF, 0xFF, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(d, expected);
  // AND the extremes of int32 survive a round trip
  divsnav_can_encoder_positions ext{std::numeric_limits<std::int32_t>::min(),
                                    std::numeric_limits<std::int32_t>::max()};
  ASSERT_EQ(divsnav_can_pack_encoder_positions(&ext, d.data()), 8);
  divsnav_can_encoder_positions back{};
  ASSERT_TRUE(divsnav_can_unpack_encoder_positions(&back, d.data(), 8));
  EXPECT_EQ(back.left_counts, ext.left_counts);
  EXPECT_EQ(back.right_counts, ext.right_counts);
}

TEST(CanProtocolLayout, SetWheelVelocityIsInMilliradiansPerSecond) {
  // GIVEN left 1.5 rad/s and right -0.25 rad/s
  divsnav_can_set_wheel_velocity m{1.5f, -0.25f};
  Bytes d{};
  // WHEN packed  THEN 1500 = 0x05DC and -250 = 0xFF06, little-endian
  ASSERT_EQ(divsnav_can_pack_set_wheel_velocity(&m, d.data()), 4);
  EXPECT_EQ(d[0], 0xDC);
  EXPECT_EQ(d[1], 0x05);
  EXPECT_EQ(d[2], 0x06);
  EXPECT_EQ(d[3], 0xFF);
}

TEST(CanProtocolLayout, EncoderVelocitiesCarryTheSampleCounterAndZeroPadding) {
  divsnav_can_encoder_velocities m{-32.768f, 0.001f, 200};
  Bytes d;
  d.fill(0xEE);
  ASSERT_EQ(divsnav_can_pack_encoder_velocities(&m, d.data()), 8);
  const Bytes expected{0x00, 0x80, 0x01, 0x00, 200, 0, 0, 0};
  EXPECT_EQ(d, expected);
}

TEST(CanProtocolLayout, LimitsAndTimeout) {
  divsnav_can_set_limits l{12.345f, 40.0f};
  Bytes d{};
  ASSERT_EQ(divsnav_can_pack_set_limits(&l, d.data()), 4);
  // 12345 = 0x3039, 4000 = 0x0FA0
  EXPECT_EQ(d[0], 0x39);
  EXPECT_EQ(d[1], 0x30);
  EXPECT_EQ(d[2], 0xA0);
  EXPECT_EQ(d[3], 0x0F);
  divsnav_can_set_command_timeout t{300};
  ASSERT_EQ(divsnav_can_pack_set_command_timeout(&t, d.data()), 2);
  EXPECT_EQ(d[0], 0x2C);
  EXPECT_EQ(d[1], 0x01);
}

TEST(CanProtocolSaturation, OutOfRangeAndNanValuesAreClampedNotWrapped) {
  // GIVEN values beyond int16 and a NaN
  divsnav_can_set_wheel_velocity m{100.0f, std::numeric_limits<float>::quiet_NaN()};
  Bytes d{};
  (void)divsnav_can_pack_set_wheel_velocity(&m, d.data());
  divsnav_can_set_wheel_velocity back{};
  ASSERT_TRUE(divsnav_can_unpack_set_wheel_velocity(&back, d.data(), 4));
  // THEN the large value saturates at +32.767 and NaN becomes 0 (a stop, never a jump)
  EXPECT_FLOAT_EQ(back.left_rad_s, 32.767f);
  EXPECT_FLOAT_EQ(back.right_rad_s, 0.0f);
  // AND negative limits saturate at 0
  divsnav_can_set_limits l{-1.0f, -5.0f};
  (void)divsnav_can_pack_set_limits(&l, d.data());
  EXPECT_EQ(d[0] | d[1] | d[2] | d[3], 0);
}

TEST(CanProtocolRoundTrip, VelocitiesRoundToTheNearestStep) {
  for (float v : {0.0f, 0.0004f, 0.0006f, -0.0006f, 3.14159f, -20.0f, 32.7f}) {
    divsnav_can_set_wheel_velocity m{v, -v};
    Bytes d{};
    (void)divsnav_can_pack_set_wheel_velocity(&m, d.data());
    divsnav_can_set_wheel_velocity back{};
    ASSERT_TRUE(divsnav_can_unpack_set_wheel_velocity(&back, d.data(), 4));
    const double expected = std::round(static_cast<double>(v) * 1000.0) / 1000.0;
    EXPECT_NEAR(static_cast<double>(back.left_rad_s), expected, 1e-6) << v;
    EXPECT_NEAR(static_cast<double>(back.right_rad_s), -expected, 1e-6) << v;
  }
}

TEST(CanProtocolUnpack, WrongDlcIsRejectedAndLeavesTheOutputUntouched) {
  const Bytes d{1, 2, 3, 4, 5, 6, 7, 8};
  divsnav_can_heartbeat hb{7, 7, 7, 7};
  EXPECT_FALSE(divsnav_can_unpack_heartbeat(&hb, d.data(), 7));
  EXPECT_EQ(hb.error_bits, 7u);
  divsnav_can_encoder_positions p{5, 5};
  EXPECT_FALSE(divsnav_can_unpack_encoder_positions(&p, d.data(), 4));
  EXPECT_EQ(p.left_counts, 5);
  divsnav_can_encoder_velocities v{};
  EXPECT_FALSE(divsnav_can_unpack_encoder_velocities(&v, d.data(), 0));
  divsnav_can_set_wheel_velocity s{};
  EXPECT_FALSE(divsnav_can_unpack_set_wheel_velocity(&s, d.data(), 8));
  divsnav_can_set_command_timeout t{};
  EXPECT_FALSE(divsnav_can_unpack_set_command_timeout(&t, d.data(), 3));
  divsnav_can_set_limits l{};
  EXPECT_FALSE(divsnav_can_unpack_set_limits(&l, d.data(), 2));
}

}  // namespace
