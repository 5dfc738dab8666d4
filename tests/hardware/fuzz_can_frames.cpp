// Fuzz target: CAN payloads as the daemon and the firmware see them. The input is cut into
// 11-byte records (flags/DLC, 11-bit id in two bytes, 8 data bytes), each a frame handed to
// MotorControllerClient::handle() and FirmwareModel::receive(), with model steps in between.
// Every frame must land in exactly one of the client's counters (or be legitimate traffic of
// another commander), and the model must stay within its limits with finite values.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "divsnav/hardware/motor_controller_client.h"
#include "divsnav_can.h"
#include "firmware_iface/model/firmware_model.h"

namespace {

/// A bus that never has anything: handle() is fed directly.
class NullBus final : public divsnav::hw::CanBus {
 public:
  divsnav::hw::Status configure() override { return divsnav::hw::Status::kOk; }
  divsnav::hw::Status activate() override { return divsnav::hw::Status::kOk; }
  divsnav::hw::Status read(divsnav::hw::CanFrame&, int) override {
    return divsnav::hw::Status::kTimeout;
  }
  divsnav::hw::Status write(const divsnav::hw::CanFrame&) override {
    return divsnav::hw::Status::kOk;
  }
  divsnav::hw::Status deactivate() override { return divsnav::hw::Status::kOk; }
  void cleanup() override {}
  const std::string& lastError() const override { return error_; }

 private:
  std::string error_;
};

bool isHostCommand(std::uint32_t cmd) {
  return cmd == DIVSNAV_CAN_CMD_ESTOP || cmd == DIVSNAV_CAN_CMD_CLEAR_ERRORS ||
         cmd == DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT || cmd == DIVSNAV_CAN_CMD_SET_LIMITS;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  NullBus bus;
  divsnav::hw::MotorControllerClient client(bus, divsnav::hw::MotorControllerConfig{});
  divsnav::firmware::FirmwareModel model;
  std::uint64_t frames = 0;
  std::uint64_t legitimate = 0;
  for (std::size_t at = 0; at + 11 <= size; at += 11) {
    divsnav::hw::CanFrame f;
    const std::uint8_t flags = data[at];
    f.dlc = static_cast<std::uint8_t>(flags & 0x0F);  // 0 … 15: DLCs above 8 must be refused
    f.extended = (flags & 0x10) != 0;
    f.error = (flags & 0x20) != 0;
    f.id = (static_cast<std::uint32_t>(data[at + 1]) |
            (static_cast<std::uint32_t>(data[at + 2]) << 8)) &
           (f.extended ? 0x1FFFFFFFu : 0x7FFu);
    for (std::size_t k = 0; k < 8; ++k)
      f.data[k] = data[at + 3 + k];
    f.timestamp_ns = static_cast<std::int64_t>(frames + 1) * 1'000'000;
    if (f.dlc > 8)
      f.dlc = 8;  // a CanFrame never claims more than its array (the bus clamps)
    ++frames;
    const std::uint32_t cmd = divsnav_can_command_of(f.id);
    if (!f.error && !f.extended && divsnav_can_node_of(f.id) == DIVSNAV_CAN_DEFAULT_NODE_ID &&
        isHostCommand(cmd) && divsnav_can_dlc_of(cmd) == f.dlc) {
      ++legitimate;
    }
    client.rx.handle(f);
    model.receive(f);
    model.step(0.001 * (flags >> 6));
    divsnav::hw::CanFrame out;
    while (model.popTransmit(out)) {
      client.rx.handle(out);
      ++frames;
    }
    divsnav::hw::EncoderSample s;
    while (client.rx.popEncoderSample(s)) {
    }
    const auto v = model.wheelVelocity();
    if (!std::isfinite(v.left) || !std::isfinite(v.right) || std::abs(v.left) > 65.536 ||
        std::abs(v.right) > 65.536 || !std::isfinite(model.wheelAngle().left)) {
      std::abort();
    }
  }
  const auto& st = client.rx.stats();
  const std::uint64_t counted = st.heartbeats + st.encoder_positions + st.encoder_velocities +
                                st.observed_setpoints + st.wrong_dlc + st.unknown_id +
                                st.other_nodes + st.error_frames + legitimate;
  if (counted != frames) {
    std::abort();  // a frame fell through the client's accounting
  }
  return 0;
}
