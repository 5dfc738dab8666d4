/*
 * divsnav_can.h — the CAN protocol between divsd and the motor-controller firmware.
 *
 * Plain C (C99 or later), header only, no allocation, no libm, no global state: the same file
 * builds on the robot's microcontroller and in the daemon. The message set is also described,
 * signal for signal, by divsnav_can.dbc next to this file (for candump/cantools/SavvyCAN
 * users); tests/firmware_iface/ parses that DBC and checks it against the functions below, so
 * the two cannot drift apart.
 *
 * Convention: ODrive "CAN Simple".
 *  - Classic CAN, 11-bit identifiers: id = node_id << 5 | command_id (node 0 … 63, command
 *    0 … 31). One node is one motor controller driving both wheels of the robot.
 *  - Payloads are little-endian (Intel byte order); signals are scaled integers in SI units:
 *    wheel angles in radians, wheel angular velocities in rad/s, times in milliseconds.
 *  - The daemon owns the kinematics (wheel radii, track width): the firmware only knows wheel
 *    rotation, so a calibration never needs a firmware change.
 *
 * Messages (direction, nominal rate, DLC):
 *  - HEARTBEAT          firmware → host, 10 Hz, 8: error bits, state, alive counter, age of
 *                       the last velocity set-point.
 *  - ESTOP              host → firmware, on demand, 0: latched stop; only CLEAR_ERRORS ends it.
 *  - ENCODER_POSITIONS  firmware → host, 100 Hz, 8: left and right wheel angle, one sample.
 *  - ENCODER_VELOCITIES firmware → host, 100 Hz, 8: left and right wheel velocity of the same
 *                       sample, and a sample counter shared with nothing else.
 *  - SET_WHEEL_VELOCITY host → firmware, ≥ 1 / timeout, 4: left and right wheel velocity
 *                       set-points. Every valid one feeds the deadman.
 *  - SET_COMMAND_TIMEOUT host → firmware, on demand, 2: deadman timeout.
 *  - SET_LIMITS         host → firmware, on demand, 4: velocity and acceleration limits.
 *  - CLEAR_ERRORS       host → firmware, on demand, 0: clears latched errors and the estop.
 *
 * Wheel angles are signed 32-bit counts of DIVSNAV_CAN_POSITION_RAD_PER_COUNT that wrap
 * modulo 2^32 (±214 748 rad, about 21 km of travel on a 0.1 m wheel): a receiver takes
 * differences of consecutive samples modulo 2^32 and never reads them as absolute. They
 * restart at 0 when the firmware boots (the heartbeat's state says BOOT for the first report).
 *
 * Pack functions saturate out-of-range values to the signal's range and turn NaN into 0;
 * unpack functions reject a payload whose DLC differs from the message's (return false).
 */
#ifndef DIVSNAV_CAN_H
#define DIVSNAV_CAN_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- identifiers ---------------------------------------------------------------------- */

#define DIVSNAV_CAN_NODE_BITS 6u
#define DIVSNAV_CAN_COMMAND_BITS 5u
#define DIVSNAV_CAN_COMMAND_MASK 0x1Fu
#define DIVSNAV_CAN_NODE_MASK 0x3Fu
/** Node id of the motor controller on the robot, and the one divsnav_can.dbc is written for. */
#define DIVSNAV_CAN_DEFAULT_NODE_ID 1u

/** Command ids (the low 5 bits of the identifier); numbers follow ODrive where one exists. */
enum divsnav_can_command {
  DIVSNAV_CAN_CMD_HEARTBEAT = 0x01,
  DIVSNAV_CAN_CMD_ESTOP = 0x02,
  DIVSNAV_CAN_CMD_ENCODER_POSITIONS = 0x09,
  DIVSNAV_CAN_CMD_ENCODER_VELOCITIES = 0x0A,
  DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY = 0x0D,
  DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT = 0x0E,
  DIVSNAV_CAN_CMD_SET_LIMITS = 0x0F,
  DIVSNAV_CAN_CMD_CLEAR_ERRORS = 0x18
};

/** Payload lengths, bytes. */
#define DIVSNAV_CAN_DLC_HEARTBEAT 8u
#define DIVSNAV_CAN_DLC_ESTOP 0u
#define DIVSNAV_CAN_DLC_ENCODER_POSITIONS 8u
#define DIVSNAV_CAN_DLC_ENCODER_VELOCITIES 8u
#define DIVSNAV_CAN_DLC_SET_WHEEL_VELOCITY 4u
#define DIVSNAV_CAN_DLC_SET_COMMAND_TIMEOUT 2u
#define DIVSNAV_CAN_DLC_SET_LIMITS 4u
#define DIVSNAV_CAN_DLC_CLEAR_ERRORS 0u

/** \brief The 11-bit identifier of \a command on \a node_id. */
static inline uint32_t divsnav_can_id(uint32_t node_id, uint32_t command) {
  return ((node_id & DIVSNAV_CAN_NODE_MASK) << DIVSNAV_CAN_COMMAND_BITS) |
         (command & DIVSNAV_CAN_COMMAND_MASK);
}
/** \brief The node id part of an 11-bit identifier. */
static inline uint32_t divsnav_can_node_of(uint32_t id) {
  return (id >> DIVSNAV_CAN_COMMAND_BITS) & DIVSNAV_CAN_NODE_MASK;
}
/** \brief The command id part of an 11-bit identifier. */
static inline uint32_t divsnav_can_command_of(uint32_t id) {
  return id & DIVSNAV_CAN_COMMAND_MASK;
}

/**
 * \brief The payload length of \a command, or -1 for a command this protocol does not define.
 */
static inline int divsnav_can_dlc_of(uint32_t command) {
  switch (command) {
    case DIVSNAV_CAN_CMD_HEARTBEAT:
      return (int)DIVSNAV_CAN_DLC_HEARTBEAT;
    case DIVSNAV_CAN_CMD_ESTOP:
      return (int)DIVSNAV_CAN_DLC_ESTOP;
    case DIVSNAV_CAN_CMD_ENCODER_POSITIONS:
      return (int)DIVSNAV_CAN_DLC_ENCODER_POSITIONS;
    case DIVSNAV_CAN_CMD_ENCODER_VELOCITIES:
      return (int)DIVSNAV_CAN_DLC_ENCODER_VELOCITIES;
    case DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY:
      return (int)DIVSNAV_CAN_DLC_SET_WHEEL_VELOCITY;
    case DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT:
      return (int)DIVSNAV_CAN_DLC_SET_COMMAND_TIMEOUT;
    case DIVSNAV_CAN_CMD_SET_LIMITS:
      return (int)DIVSNAV_CAN_DLC_SET_LIMITS;
    case DIVSNAV_CAN_CMD_CLEAR_ERRORS:
      return (int)DIVSNAV_CAN_DLC_CLEAR_ERRORS;
    default:
      return -1;
  }
}

/* ---- scales (physical value = raw * scale) ---------------------------------------------- */

#define DIVSNAV_CAN_POSITION_RAD_PER_COUNT 1e-4       /**< wheel angle, int32 */
#define DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT 1e-3     /**< wheel velocity, int16 */
#define DIVSNAV_CAN_MAX_VELOCITY_RAD_S_PER_COUNT 1e-3 /**< velocity limit, uint16 */
#define DIVSNAV_CAN_MAX_ACCEL_RAD_S2_PER_COUNT 1e-2   /**< acceleration limit, uint16 */

/* ---- firmware state and error bits ------------------------------------------------------ */

/** Heartbeat state. */
enum divsnav_can_state {
  DIVSNAV_CAN_STATE_BOOT = 0,    /**< first report after power-up: encoder counts restarted */
  DIVSNAV_CAN_STATE_IDLE = 1,    /**< no fresh set-point: wheels held at zero velocity */
  DIVSNAV_CAN_STATE_RUNNING = 2, /**< following fresh set-points */
  DIVSNAV_CAN_STATE_ESTOP = 3,   /**< latched stop; CLEAR_ERRORS returns to IDLE */
  DIVSNAV_CAN_STATE_FAULT = 4    /**< a fault bit other than the informational ones is set */
};

/** Heartbeat error bits. */
#define DIVSNAV_CAN_ERROR_COMMAND_TIMEOUT (1u << 0) /**< deadman expired since last clear */
#define DIVSNAV_CAN_ERROR_ESTOP (1u << 1)           /**< ESTOP received, latched */
#define DIVSNAV_CAN_ERROR_BAD_FRAME (1u << 2)       /**< a frame with a wrong DLC was received */
#define DIVSNAV_CAN_ERROR_CONFIG_REJECTED (1u << 3) /**< a SET_* value was out of range */
#define DIVSNAV_CAN_ERROR_ENCODER (1u << 4)         /**< an encoder stopped answering: FAULT */
#define DIVSNAV_CAN_ERROR_OVERSPEED (1u << 5)       /**< a set-point was clamped to the limit */

/** Accepted deadman timeouts, milliseconds (the deadman can never be switched off). */
#define DIVSNAV_CAN_COMMAND_TIMEOUT_MIN_MS 10u
#define DIVSNAV_CAN_COMMAND_TIMEOUT_MAX_MS 5000u

/* ---- messages, in physical units --------------------------------------------------------- */

/** HEARTBEAT: error bits [0,32) u32, state [32,40) u8, alive counter [40,48) u8,
 *  command age [48,64) u16 ms. */
struct divsnav_can_heartbeat {
  uint32_t error_bits;     /**< DIVSNAV_CAN_ERROR_* */
  uint8_t state;           /**< enum divsnav_can_state */
  uint8_t alive_counter;   /**< +1 per heartbeat, wraps */
  uint16_t command_age_ms; /**< time since the last valid set-point, saturates at 65535 */
};

/** ENCODER_POSITIONS: left [0,32) i32, right [32,64) i32, counts of 1e-4 rad, wrapping. */
struct divsnav_can_encoder_positions {
  int32_t left_counts;
  int32_t right_counts;
};

/** ENCODER_VELOCITIES: left [0,16) i16, right [16,32) i16 (1e-3 rad/s), sample counter
 *  [32,40) u8 (+1 per encoder sample, wraps), reserved [40,64) = 0. */
struct divsnav_can_encoder_velocities {
  float left_rad_s;
  float right_rad_s;
  uint8_t sample_counter;
};

/** SET_WHEEL_VELOCITY: left [0,16) i16, right [16,32) i16, 1e-3 rad/s (±32.767 rad/s). */
struct divsnav_can_set_wheel_velocity {
  float left_rad_s;
  float right_rad_s;
};

/** SET_COMMAND_TIMEOUT: timeout [0,16) u16 ms, accepted in [10, 5000]. */
struct divsnav_can_set_command_timeout {
  uint16_t timeout_ms;
};

/** SET_LIMITS: max velocity [0,16) u16 (1e-3 rad/s), max acceleration [16,32) u16 (1e-2 rad/s²). */
struct divsnav_can_set_limits {
  float max_velocity_rad_s;
  float max_accel_rad_s2;
};

/* ---- byte helpers ----------------------------------------------------------------------- */

static inline void divsnav_can_put_u16(uint8_t* d, uint16_t v) {
  d[0] = (uint8_t)(v & 0xFFu);
  d[1] = (uint8_t)(v >> 8);
}
static inline void divsnav_can_put_u32(uint8_t* d, uint32_t v) {
  d[0] = (uint8_t)(v & 0xFFu);
  d[1] = (uint8_t)((v >> 8) & 0xFFu);
  d[2] = (uint8_t)((v >> 16) & 0xFFu);
  d[3] = (uint8_t)(v >> 24);
}
static inline uint16_t divsnav_can_get_u16(const uint8_t* d) {
  return (uint16_t)((uint16_t)d[0] | (uint16_t)((uint16_t)d[1] << 8));
}
static inline uint32_t divsnav_can_get_u32(const uint8_t* d) {
  return (uint32_t)d[0] | ((uint32_t)d[1] << 8) | ((uint32_t)d[2] << 16) | ((uint32_t)d[3] << 24);
}
/* Two's complement conversions written without implementation-defined casts. */
static inline uint16_t divsnav_can_from_i16(int16_t v) {
  return v < 0 ? (uint16_t)(65536 + (int32_t)v) : (uint16_t)v;
}
static inline int16_t divsnav_can_to_i16(uint16_t v) {
  return v >= 0x8000u ? (int16_t)((int32_t)v - 65536) : (int16_t)v;
}
static inline uint32_t divsnav_can_from_i32(int32_t v) {
  return v < 0 ? (uint32_t)((int64_t)v + 4294967296LL) : (uint32_t)v;
}
static inline int32_t divsnav_can_to_i32(uint32_t v) {
  return v >= 0x80000000u ? (int32_t)((int64_t)v - 4294967296LL) : (int32_t)v;
}

/** \brief round(value / scale) saturated to [lo, hi]; NaN gives 0. */
static inline int32_t divsnav_can_quantize(double value, double scale, int32_t lo, int32_t hi) {
  double raw = value / scale;
  if (!(raw == raw))
    return 0; /* NaN */
  if (raw <= (double)lo)
    return lo;
  if (raw >= (double)hi)
    return hi;
  return (int32_t)(raw >= 0.0 ? raw + 0.5 : raw - 0.5);
}

/* ---- pack: write the payload into data[0 … dlc-1], return the DLC ------------------------- */

static inline uint8_t divsnav_can_pack_heartbeat(const struct divsnav_can_heartbeat* m,
                                                 uint8_t data[8]) {
  divsnav_can_put_u32(&data[0], m->error_bits);
  data[4] = m->state;
  data[5] = m->alive_counter;
  divsnav_can_put_u16(&data[6], m->command_age_ms);
  return (uint8_t)DIVSNAV_CAN_DLC_HEARTBEAT;
}

static inline uint8_t divsnav_can_pack_encoder_positions(
    const struct divsnav_can_encoder_positions* m, uint8_t data[8]) {
  divsnav_can_put_u32(&data[0], divsnav_can_from_i32(m->left_counts));
  divsnav_can_put_u32(&data[4], divsnav_can_from_i32(m->right_counts));
  return (uint8_t)DIVSNAV_CAN_DLC_ENCODER_POSITIONS;
}

static inline uint8_t divsnav_can_pack_encoder_velocities(
    const struct divsnav_can_encoder_velocities* m, uint8_t data[8]) {
  int32_t l = divsnav_can_quantize((double)m->left_rad_s, DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT,
                                   -32768, 32767);
  int32_t r = divsnav_can_quantize((double)m->right_rad_s, DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT,
                                   -32768, 32767);
  divsnav_can_put_u16(&data[0], divsnav_can_from_i16((int16_t)l));
  divsnav_can_put_u16(&data[2], divsnav_can_from_i16((int16_t)r));
  data[4] = m->sample_counter;
  data[5] = 0;
  data[6] = 0;
  data[7] = 0;
  return (uint8_t)DIVSNAV_CAN_DLC_ENCODER_VELOCITIES;
}

static inline uint8_t divsnav_can_pack_set_wheel_velocity(
    const struct divsnav_can_set_wheel_velocity* m, uint8_t data[8]) {
  int32_t l = divsnav_can_quantize((double)m->left_rad_s, DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT,
                                   -32768, 32767);
  int32_t r = divsnav_can_quantize((double)m->right_rad_s, DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT,
                                   -32768, 32767);
  divsnav_can_put_u16(&data[0], divsnav_can_from_i16((int16_t)l));
  divsnav_can_put_u16(&data[2], divsnav_can_from_i16((int16_t)r));
  return (uint8_t)DIVSNAV_CAN_DLC_SET_WHEEL_VELOCITY;
}

static inline uint8_t divsnav_can_pack_set_command_timeout(
    const struct divsnav_can_set_command_timeout* m, uint8_t data[8]) {
  divsnav_can_put_u16(&data[0], m->timeout_ms);
  return (uint8_t)DIVSNAV_CAN_DLC_SET_COMMAND_TIMEOUT;
}

static inline uint8_t divsnav_can_pack_set_limits(const struct divsnav_can_set_limits* m,
                                                  uint8_t data[8]) {
  int32_t v = divsnav_can_quantize((double)m->max_velocity_rad_s,
                                   DIVSNAV_CAN_MAX_VELOCITY_RAD_S_PER_COUNT, 0, 65535);
  int32_t a = divsnav_can_quantize((double)m->max_accel_rad_s2,
                                   DIVSNAV_CAN_MAX_ACCEL_RAD_S2_PER_COUNT, 0, 65535);
  divsnav_can_put_u16(&data[0], (uint16_t)v);
  divsnav_can_put_u16(&data[2], (uint16_t)a);
  return (uint8_t)DIVSNAV_CAN_DLC_SET_LIMITS;
}

/* ---- unpack: false when dlc is not the message's DLC (then *m is left unchanged) ---------- */

static inline bool divsnav_can_unpack_heartbeat(struct divsnav_can_heartbeat* m,
                                                const uint8_t* data, uint8_t dlc) {
  if (dlc != DIVSNAV_CAN_DLC_HEARTBEAT)
    return false;
  m->error_bits = divsnav_can_get_u32(&data[0]);
  m->state = data[4];
  m->alive_counter = data[5];
  m->command_age_ms = divsnav_can_get_u16(&data[6]);
  return true;
}

static inline bool divsnav_can_unpack_encoder_positions(struct divsnav_can_encoder_positions* m,
                                                        const uint8_t* data, uint8_t dlc) {
  if (dlc != DIVSNAV_CAN_DLC_ENCODER_POSITIONS)
    return false;
  m->left_counts = divsnav_can_to_i32(divsnav_can_get_u32(&data[0]));
  m->right_counts = divsnav_can_to_i32(divsnav_can_get_u32(&data[4]));
  return true;
}

static inline bool divsnav_can_unpack_encoder_velocities(struct divsnav_can_encoder_velocities* m,
                                                         const uint8_t* data, uint8_t dlc) {
  if (dlc != DIVSNAV_CAN_DLC_ENCODER_VELOCITIES)
    return false;
  m->left_rad_s = (float)(divsnav_can_to_i16(divsnav_can_get_u16(&data[0])) *
                          DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT);
  m->right_rad_s = (float)(divsnav_can_to_i16(divsnav_can_get_u16(&data[2])) *
                           DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT);
  m->sample_counter = data[4];
  return true;
}

static inline bool divsnav_can_unpack_set_wheel_velocity(struct divsnav_can_set_wheel_velocity* m,
                                                         const uint8_t* data, uint8_t dlc) {
  if (dlc != DIVSNAV_CAN_DLC_SET_WHEEL_VELOCITY)
    return false;
  m->left_rad_s = (float)(divsnav_can_to_i16(divsnav_can_get_u16(&data[0])) *
                          DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT);
  m->right_rad_s = (float)(divsnav_can_to_i16(divsnav_can_get_u16(&data[2])) *
                           DIVSNAV_CAN_VELOCITY_RAD_S_PER_COUNT);
  return true;
}

static inline bool divsnav_can_unpack_set_command_timeout(struct divsnav_can_set_command_timeout* m,
                                                          const uint8_t* data, uint8_t dlc) {
  if (dlc != DIVSNAV_CAN_DLC_SET_COMMAND_TIMEOUT)
    return false;
  m->timeout_ms = divsnav_can_get_u16(&data[0]);
  return true;
}

static inline bool divsnav_can_unpack_set_limits(struct divsnav_can_set_limits* m,
                                                 const uint8_t* data, uint8_t dlc) {
  if (dlc != DIVSNAV_CAN_DLC_SET_LIMITS)
    return false;
  m->max_velocity_rad_s =
      (float)(divsnav_can_get_u16(&data[0]) * DIVSNAV_CAN_MAX_VELOCITY_RAD_S_PER_COUNT);
  m->max_accel_rad_s2 =
      (float)(divsnav_can_get_u16(&data[2]) * DIVSNAV_CAN_MAX_ACCEL_RAD_S2_PER_COUNT);
  return true;
}

/** \brief Converts wrapping position counts to radians (for one sample, not for differences). */
static inline double divsnav_can_counts_to_rad(int32_t counts) {
  return counts * DIVSNAV_CAN_POSITION_RAD_PER_COUNT;
}

#ifdef __cplusplus
}
#endif

#endif /* DIVSNAV_CAN_H */
