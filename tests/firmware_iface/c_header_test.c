/* Compiles divsnav_can.h as strict C99 (as the firmware does) and checks a few hand-computed
 * layouts from C. Exit status 0 = pass; each failure prints one line. */
#include <stdio.h>
#include <string.h>

#include "divsnav_can.h"

static int failures = 0;

static void expect_bytes(const char* what, const uint8_t* got, const uint8_t* want, size_t n) {
  if (memcmp(got, want, n) != 0) {
    size_t i;
    printf("FAIL %s:", what);
    for (i = 0; i < n; ++i)
      printf(" %02x", got[i]);
    printf("\n");
    ++failures;
  }
}

int main(void) {
  uint8_t d[8] = {0};
  struct divsnav_can_heartbeat hb = {DIVSNAV_CAN_ERROR_ESTOP, DIVSNAV_CAN_STATE_ESTOP, 1, 65535};
  static const uint8_t hb_want[8] = {0x02, 0, 0, 0, 0x03, 0x01, 0xFF, 0xFF};
  struct divsnav_can_set_wheel_velocity sp = {-1.0f, 0.5f};
  static const uint8_t sp_want[4] = {0x18, 0xFC, 0xF4, 0x01}; /* -1000, 500 */
  struct divsnav_can_encoder_positions ep;

  if (divsnav_can_pack_heartbeat(&hb, d) != 8)
    ++failures;
  expect_bytes("heartbeat", d, hb_want, 8);
  if (divsnav_can_pack_set_wheel_velocity(&sp, d) != 4)
    ++failures;
  expect_bytes("set_wheel_velocity", d, sp_want, 4);
  d[0] = 0x00;
  d[1] = 0x00;
  d[2] = 0x00;
  d[3] = 0x80; /* INT32_MIN */
  d[4] = 0xFE;
  d[5] = 0xFF;
  d[6] = 0xFF;
  d[7] = 0xFF; /* -2 */
  if (!divsnav_can_unpack_encoder_positions(&ep, d, 8) || ep.left_counts != INT32_MIN ||
      ep.right_counts != -2) {
    printf("FAIL encoder_positions %ld %ld\n", (long)ep.left_counts, (long)ep.right_counts);
    ++failures;
  }
  if (divsnav_can_id(DIVSNAV_CAN_DEFAULT_NODE_ID, DIVSNAV_CAN_CMD_ENCODER_POSITIONS) != 0x29u) {
    printf("FAIL id\n");
    ++failures;
  }
  if (failures == 0)
    printf("c_header_test: all checks passed\n");
  return failures == 0 ? 0 : 1;
}
