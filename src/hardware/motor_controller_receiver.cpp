#include "divsnav/hardware/motor_controller_receiver.h"

#include <linux/can/error.h>

#include <algorithm>

#include "divsnav_can.h"

namespace divsnav::hw {

const char* toString(MotorControllerHealth health) {
  switch (health) {
    case MotorControllerHealth::kBusOff:
      return "bus-off";
    case MotorControllerHealth::kNeverHeard:
      return "never-heard";
    case MotorControllerHealth::kHeartbeatLost:
      return "heartbeat-lost";
    case MotorControllerHealth::kEncoderLost:
      return "encoder-lost";
    case MotorControllerHealth::kFirmwareStopped:
      return "firmware-stopped";
    case MotorControllerHealth::kOk:
      return "ok";
  }
  return "unknown";
}

MotorControllerReceiver::MotorControllerReceiver(CanBus& bus, const MotorControllerConfig& config)
    : bus_(bus), config_(config) {
  config_.node_id &= DIVSNAV_CAN_NODE_MASK;
}

Status MotorControllerReceiver::poll(int timeout_ms, int max_frames) {
  Status result = Status::kTimeout;
  for (int i = 0; i < max_frames; ++i) {
    CanFrame frame;
    const Status s = bus_.read(frame, i == 0 ? timeout_ms : 0);
    if (s != Status::kOk) {
      return i == 0 ? s : Status::kOk;
    }
    if (observer_ != nullptr) {
      observer_(observer_context_, frame);
    }
    handle(frame);
    result = Status::kOk;
  }
  return result;
}

void MotorControllerReceiver::handle(const CanFrame& frame) {
  if (frame.error) {
    ++stats_.error_frames;
    if ((frame.id & CAN_ERR_BUSOFF) != 0) {
      bus_off_ = true;
      bus_off_ns_ = frame.timestamp_ns;
    }
    if ((frame.id & CAN_ERR_RESTARTED) != 0) {
      bus_off_ = false;
    }
    return;
  }
  if (frame.extended || frame.id > 0x7FF) {
    ++stats_.unknown_id;
    return;
  }
  if (divsnav_can_node_of(frame.id) != config_.node_id) {
    ++stats_.other_nodes;
    return;
  }
  // Anything decodable from our node proves the bus works again after a bus-off.
  if (bus_off_ && frame.timestamp_ns > bus_off_ns_) {
    bus_off_ = false;
  }

  const std::uint8_t* d = frame.data.data();
  switch (divsnav_can_command_of(frame.id)) {
    case DIVSNAV_CAN_CMD_HEARTBEAT: {
      divsnav_can_heartbeat m{};
      if (!divsnav_can_unpack_heartbeat(&m, d, frame.dlc)) {
        break;
      }
      status_ = {m.error_bits, m.state, m.alive_counter, m.command_age_ms, frame.timestamp_ns};
      ++stats_.heartbeats;
      return;
    }
    case DIVSNAV_CAN_CMD_ENCODER_POSITIONS: {
      divsnav_can_encoder_positions m{};
      if (!divsnav_can_unpack_encoder_positions(&m, d, frame.dlc)) {
        break;
      }
      ++stats_.encoder_positions;
      last_encoder_ns_ = frame.timestamp_ns;
      if (sample_count_ == kSampleRing) {
        sample_head_ = (sample_head_ + 1) % kSampleRing;
        --sample_count_;
        ++stats_.samples_dropped;
      }
      samples_[(sample_head_ + sample_count_) % kSampleRing] = {m.left_counts, m.right_counts,
                                                                frame.timestamp_ns};
      ++sample_count_;
      return;
    }
    case DIVSNAV_CAN_CMD_ENCODER_VELOCITIES: {
      divsnav_can_encoder_velocities m{};
      if (!divsnav_can_unpack_encoder_velocities(&m, d, frame.dlc)) {
        break;
      }
      ++stats_.encoder_velocities;
      if (have_velocity_counter_) {
        const auto expected = static_cast<std::uint8_t>(velocities_.sample_counter + 1);
        stats_.sample_gaps += static_cast<std::uint8_t>(m.sample_counter - expected);
      }
      have_velocity_counter_ = true;
      velocities_ = {{static_cast<double>(m.left_rad_s), static_cast<double>(m.right_rad_s)},
                     m.sample_counter,
                     frame.timestamp_ns};
      return;
    }
    case DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY: {
      divsnav_can_set_wheel_velocity m{};
      if (!divsnav_can_unpack_set_wheel_velocity(&m, d, frame.dlc)) {
        break;
      }
      ++stats_.observed_setpoints;
      observed_setpoint_.timestamp_ns = frame.timestamp_ns;
      observed_setpoint_.wheel_speed_radps = {static_cast<double>(m.left_rad_s),
                                              static_cast<double>(m.right_rad_s)};
      return;
    }
    default:
      // Commands only a host sends (ESTOP, SET_*, CLEAR_ERRORS) from another commander are
      // legitimate traffic but nothing to decode here; anything undefined is an unknown id.
      if (divsnav_can_dlc_of(divsnav_can_command_of(frame.id)) < 0) {
        ++stats_.unknown_id;
      } else if (divsnav_can_dlc_of(divsnav_can_command_of(frame.id)) != frame.dlc) {
        ++stats_.wrong_dlc;
      }
      return;
  }
  ++stats_.wrong_dlc;  // a known message whose unpack refused the length
}

bool MotorControllerReceiver::popEncoderSample(EncoderSample& sample) {
  if (sample_count_ == 0) {
    return false;
  }
  sample = samples_[sample_head_];
  sample_head_ = (sample_head_ + 1) % kSampleRing;
  --sample_count_;
  return true;
}

MotorControllerHealth MotorControllerReceiver::health(std::int64_t now_ns) const {
  if (bus_off_) {
    return MotorControllerHealth::kBusOff;
  }
  if (status_.timestamp_ns == 0) {
    return MotorControllerHealth::kNeverHeard;
  }
  if (now_ns - status_.timestamp_ns > config_.heartbeat_timeout_ns) {
    return MotorControllerHealth::kHeartbeatLost;
  }
  if (last_encoder_ns_ == 0 || now_ns - last_encoder_ns_ > config_.encoder_timeout_ns) {
    return MotorControllerHealth::kEncoderLost;
  }
  if (status_.state == DIVSNAV_CAN_STATE_ESTOP || status_.state == DIVSNAV_CAN_STATE_FAULT) {
    return MotorControllerHealth::kFirmwareStopped;
  }
  return MotorControllerHealth::kOk;
}

}  // namespace divsnav::hw
