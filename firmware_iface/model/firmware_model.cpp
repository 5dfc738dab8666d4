#include "firmware_iface/model/firmware_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace divsnav::firmware {

namespace {

constexpr double kNsPerS = 1e9;

std::int64_t toNs(double s) {
  return static_cast<std::int64_t>(std::llround(s * kNsPerS));
}

/// Moves \a value towards \a target by at most \a max_step.
double rampTowards(double value, double target, double max_step) {
  if (target > value)
    return std::min(target, value + max_step);
  return std::max(target, value - max_step);
}

/// Wheel angle in rad → protocol counts, wrapping modulo 2^32 as the protocol says.
std::int32_t toCounts(double angle_rad) {
  const double counts = std::nearbyint(angle_rad / DIVSNAV_CAN_POSITION_RAD_PER_COUNT);
  // fmod keeps the value exact for any |angle| a simulation reaches (< 2^53 counts).
  double wrapped = std::fmod(counts, 4294967296.0);
  if (wrapped < 0)
    wrapped += 4294967296.0;
  return divsnav_can_to_i32(static_cast<std::uint32_t>(wrapped));
}

}  // namespace

FirmwareModel::FirmwareModel(const FirmwareModelConfig& config)
    : config_(config),
      tick_ns_(std::max<std::int64_t>(1000, toNs(config.tick_s))),
      command_timeout_s_(config.command_timeout_s),
      max_velocity_rad_s_(config.max_velocity_rad_s),
      max_accel_rad_s2_(config.max_accel_rad_s2) {
  config_.node_id &= DIVSNAV_CAN_NODE_MASK;
  config_.speed_loop_time_constant_s = std::max(0.0, config_.speed_loop_time_constant_s);
  config_.heartbeat_period_s = std::max(config_.heartbeat_period_s, config_.tick_s);
  config_.encoder_period_s = std::max(config_.encoder_period_s, config_.tick_s);
  // Encoder samples sit on a regular grid (k · period, k ≥ 1); the BOOT heartbeat goes out at
  // the first tick.
  next_encoder_ns_ = toNs(config_.encoder_period_s);
}

std::uint8_t FirmwareModel::state() const {
  if (estop_)
    return DIVSNAV_CAN_STATE_ESTOP;
  if (encoder_fault_)
    return DIVSNAV_CAN_STATE_FAULT;
  if (booting_)
    return DIVSNAV_CAN_STATE_BOOT;
  return setpointFresh() ? DIVSNAV_CAN_STATE_RUNNING : DIVSNAV_CAN_STATE_IDLE;
}

bool FirmwareModel::setpointFresh() const {
  return have_setpoint_ && !estop_ && time_ns_ - last_setpoint_ns_ < toNs(command_timeout_s_);
}

void FirmwareModel::receive(const hw::CanFrame& frame) {
  if (frame.error || frame.extended || divsnav_can_node_of(frame.id) != config_.node_id ||
      frame.id > 0x7FF) {
    ++stats_.frames_ignored;
    return;
  }
  ++stats_.frames_received;
  const std::uint32_t command = divsnav_can_command_of(frame.id);
  const std::uint8_t* data = frame.data.data();
  const std::uint8_t dlc = frame.dlc;
  auto badDlc = [&] {
    ++stats_.bad_dlc;
    error_bits_ |= DIVSNAV_CAN_ERROR_BAD_FRAME;
  };
  auto rejected = [&] {
    ++stats_.config_rejected;
    error_bits_ |= DIVSNAV_CAN_ERROR_CONFIG_REJECTED;
  };

  switch (command) {
    case DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY: {
      divsnav_can_set_wheel_velocity m{};
      if (!divsnav_can_unpack_set_wheel_velocity(&m, data, dlc))
        return badDlc();
      ++stats_.setpoints;
      if (estop_)
        return;  // latched: ignored, and it does not feed the deadman either
      const double l = static_cast<double>(m.left_rad_s);
      const double r = static_cast<double>(m.right_rad_s);
      if (std::abs(l) > max_velocity_rad_s_ || std::abs(r) > max_velocity_rad_s_) {
        error_bits_ |= DIVSNAV_CAN_ERROR_OVERSPEED;
      }
      setpoint_rad_s_.left = std::clamp(l, -max_velocity_rad_s_, max_velocity_rad_s_);
      setpoint_rad_s_.right = std::clamp(r, -max_velocity_rad_s_, max_velocity_rad_s_);
      have_setpoint_ = true;
      last_setpoint_ns_ = time_ns_;
      return;
    }
    case DIVSNAV_CAN_CMD_ESTOP:
      if (dlc != DIVSNAV_CAN_DLC_ESTOP) {
        // A stop request is honoured even when malformed; the bad frame is still reported.
        badDlc();
      }
      estop_ = true;
      error_bits_ |= DIVSNAV_CAN_ERROR_ESTOP;
      setpoint_rad_s_ = {};
      have_setpoint_ = false;
      return;
    case DIVSNAV_CAN_CMD_CLEAR_ERRORS:
      if (dlc != DIVSNAV_CAN_DLC_CLEAR_ERRORS)
        return badDlc();
      estop_ = false;
      error_bits_ = 0;
      return;
    case DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT: {
      divsnav_can_set_command_timeout m{};
      if (!divsnav_can_unpack_set_command_timeout(&m, data, dlc))
        return badDlc();
      if (m.timeout_ms < DIVSNAV_CAN_COMMAND_TIMEOUT_MIN_MS ||
          m.timeout_ms > DIVSNAV_CAN_COMMAND_TIMEOUT_MAX_MS) {
        return rejected();
      }
      command_timeout_s_ = m.timeout_ms * 1e-3;
      return;
    }
    case DIVSNAV_CAN_CMD_SET_LIMITS: {
      divsnav_can_set_limits m{};
      if (!divsnav_can_unpack_set_limits(&m, data, dlc))
        return badDlc();
      if (!(m.max_velocity_rad_s > 0.0f) || !(m.max_accel_rad_s2 > 0.0f))
        return rejected();
      max_velocity_rad_s_ = static_cast<double>(m.max_velocity_rad_s);
      max_accel_rad_s2_ = static_cast<double>(m.max_accel_rad_s2);
      return;
    }
    default:
      ++stats_.unknown_command;
      return;
  }
}

void FirmwareModel::step(double dt_s) {
  if (!(dt_s > 0.0))
    return;
  pending_ns_ += toNs(dt_s);
  const std::int64_t ticks = pending_ns_ / tick_ns_;
  pending_ns_ -= ticks * tick_ns_;
  external_step_ticks_ = ticks;
  for (external_tick_ = 1; external_tick_ <= ticks; ++external_tick_)
    tick();
  if (ticks > 0)
    external_from_rad_ = external_to_rad_;
}

void FirmwareModel::tick() {
  const double dt = static_cast<double>(tick_ns_) / kNsPerS;
  time_ns_ += tick_ns_;

  const bool fresh = setpointFresh();
  if (have_setpoint_ && !fresh && !estop_) {
    error_bits_ |= DIVSNAV_CAN_ERROR_COMMAND_TIMEOUT;
    have_setpoint_ = false;
    setpoint_rad_s_ = {};
  }
  if (encoder_fault_)
    error_bits_ |= DIVSNAV_CAN_ERROR_ENCODER;

  const bool stop = estop_ || encoder_fault_ || !fresh;
  const WheelPair target = stop ? WheelPair{} : setpoint_rad_s_;
  const double slope = estop_ ? config_.estop_decel_rad_s2 : max_accel_rad_s2_;
  reference_rad_s_.left = rampTowards(reference_rad_s_.left, target.left, slope * dt);
  reference_rad_s_.right = rampTowards(reference_rad_s_.right, target.right, slope * dt);

  const double tau = config_.speed_loop_time_constant_s;
  const double alpha = tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0;
  const WheelPair before = velocity_rad_s_;
  velocity_rad_s_.left += (reference_rad_s_.left - velocity_rad_s_.left) * alpha;
  velocity_rad_s_.right += (reference_rad_s_.right - velocity_rad_s_.right) * alpha;

  if (encoder_source_ == EncoderSource::kModel) {
    angle_rad_.left += 0.5 * (before.left + velocity_rad_s_.left) * dt;
    angle_rad_.right += 0.5 * (before.right + velocity_rad_s_.right) * dt;
  } else {
    const double f =
        static_cast<double>(external_tick_) / static_cast<double>(external_step_ticks_);
    angle_rad_.left = external_from_rad_.left +
                      (external_to_rad_.left - external_from_rad_.left) * f -
                      encoder_zero_rad_.left;
    angle_rad_.right = external_from_rad_.right +
                       (external_to_rad_.right - external_from_rad_.right) * f -
                       encoder_zero_rad_.right;
  }

  if (time_ns_ >= next_encoder_ns_) {
    next_encoder_ns_ += toNs(config_.encoder_period_s);
    if (next_encoder_ns_ <= time_ns_)
      next_encoder_ns_ = time_ns_ + toNs(config_.encoder_period_s);
    if (!encoder_fault_)
      sendEncoders();
  }
  if (time_ns_ >= next_heartbeat_ns_) {
    next_heartbeat_ns_ += toNs(config_.heartbeat_period_s);
    if (next_heartbeat_ns_ <= time_ns_) {
      next_heartbeat_ns_ = time_ns_ + toNs(config_.heartbeat_period_s);
    }
    sendHeartbeat();
  }
}

void FirmwareModel::sendHeartbeat() {
  divsnav_can_heartbeat m{};
  m.error_bits = error_bits_;
  m.state = state();
  m.alive_counter = alive_counter_++;
  const std::int64_t age_ms =
      have_setpoint_ ? (time_ns_ - last_setpoint_ns_) / 1'000'000 : std::int64_t{65535};
  m.command_age_ms = static_cast<std::uint16_t>(std::clamp<std::int64_t>(age_ms, 0, 65535));
  std::uint8_t data[8] = {};
  const std::uint8_t dlc = divsnav_can_pack_heartbeat(&m, data);
  transmit(DIVSNAV_CAN_CMD_HEARTBEAT, data, dlc);
  booting_ = false;
}

void FirmwareModel::sendEncoders() {
  divsnav_can_encoder_positions p{toCounts(angle_rad_.left), toCounts(angle_rad_.right)};
  std::uint8_t data[8] = {};
  std::uint8_t dlc = divsnav_can_pack_encoder_positions(&p, data);
  transmit(DIVSNAV_CAN_CMD_ENCODER_POSITIONS, data, dlc);

  const double period = config_.encoder_period_s;
  divsnav_can_encoder_velocities v{};
  v.left_rad_s = static_cast<float>((angle_rad_.left - angle_at_last_sample_rad_.left) / period);
  v.right_rad_s = static_cast<float>((angle_rad_.right - angle_at_last_sample_rad_.right) / period);
  v.sample_counter = sample_counter_++;
  angle_at_last_sample_rad_ = angle_rad_;
  dlc = divsnav_can_pack_encoder_velocities(&v, data);
  transmit(DIVSNAV_CAN_CMD_ENCODER_VELOCITIES, data, dlc);
}

void FirmwareModel::transmit(std::uint32_t command, const std::uint8_t* data, std::uint8_t dlc) {
  if (tx_size_ == kTxQueueCapacity) {
    ++stats_.tx_dropped;
    return;
  }
  hw::CanFrame& f = tx_[(tx_head_ + tx_size_) % kTxQueueCapacity];
  f = hw::CanFrame{};
  f.id = divsnav_can_id(config_.node_id, command);
  f.dlc = dlc;
  std::copy(data, data + dlc, f.data.begin());
  f.timestamp_ns = time_ns_;
  ++tx_size_;
}

bool FirmwareModel::popTransmit(hw::CanFrame& frame) {
  if (tx_size_ == 0)
    return false;
  frame = tx_[tx_head_];
  tx_head_ = (tx_head_ + 1) % kTxQueueCapacity;
  --tx_size_;
  return true;
}

void FirmwareModel::setEncoderSource(EncoderSource source) {
  encoder_source_ = source;
  external_from_rad_ = external_to_rad_ = angle_rad_;
  encoder_zero_rad_ = {};
}

void FirmwareModel::setTrueWheelAngles(const WheelPair& angles_rad) {
  external_to_rad_ = angles_rad;
}

void FirmwareModel::setEncoderFault(bool fault) {
  encoder_fault_ = fault;
}

void FirmwareModel::reboot() {
  setpoint_rad_s_ = reference_rad_s_ = velocity_rad_s_ = {};
  // The encoders restart at zero; with an external source the true angle keeps its value.
  encoder_zero_rad_ = external_from_rad_;
  angle_rad_ = angle_at_last_sample_rad_ = {};
  have_setpoint_ = false;
  estop_ = false;
  error_bits_ = 0;
  booting_ = true;
  alive_counter_ = 0;
  sample_counter_ = 0;
  command_timeout_s_ = config_.command_timeout_s;
  max_velocity_rad_s_ = config_.max_velocity_rad_s;
  max_accel_rad_s2_ = config_.max_accel_rad_s2;
  next_heartbeat_ns_ = time_ns_;
  next_encoder_ns_ = time_ns_ + toNs(config_.encoder_period_s);
}

}  // namespace divsnav::firmware
