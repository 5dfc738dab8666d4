// divs-fwsim — the motor-controller firmware model on a real CAN interface, so that candump /
// cansend users (and a divsd on another socket) can play with the protocol without a robot.
//
//   sudo ip link add dev vcan0 type vcan && sudo ip link set vcan0 up
//   divs-fwsim --interface vcan0 &
//   candump -td vcan0                 # 021 heartbeat 10 Hz, 029/02A encoders 100 Hz
//   cansend vcan0 02D#E8030000        # left wheel 1.000 rad/s, right 0: the left count grows
//   cansend vcan0 022#                # ESTOP (latched);  cansend vcan0 038#  clears it
//
// The model is stepped by CLOCK_MONOTONIC in 1 ms ticks (clock_nanosleep, absolute); a frame
// it receives acts at its kernel receive time. Ends on SIGINT/SIGTERM or after --duration-s.
// Exit status: 0 done, 2 bad arguments or interface, 1 the bus failed while running.

// GCC 12 reports a false "potential null pointer dereference" inside libstdc++ as inlined
// into CLI11's detail::split (a known optimiser false positive). Silence it for the standard
// and CLI11 headers only: the region ends before any of this file's code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <csignal>
#include <string>
#include <vector>
#pragma GCC diagnostic pop
#include <algorithm>
#include <atomic>
#include <ctime>
#include <iomanip>
#include <iostream>

#include "divsnav/common/clock.h"
#include "divsnav/hardware/socketcan_bus.h"
#include "divsnav_can.h"
#include "firmware_iface/model/firmware_model.h"

namespace {

std::atomic<bool> g_stop{false};

void onSignal(int /*signal_number*/) {
  g_stop = true;
}

const char* stateName(std::uint8_t state) {
  switch (state) {
    case DIVSNAV_CAN_STATE_BOOT:
      return "BOOT";
    case DIVSNAV_CAN_STATE_IDLE:
      return "IDLE";
    case DIVSNAV_CAN_STATE_RUNNING:
      return "RUNNING";
    case DIVSNAV_CAN_STATE_ESTOP:
      return "ESTOP";
    case DIVSNAV_CAN_STATE_FAULT:
      return "FAULT";
    default:
      return "?";
  }
}

int run(int argc, char** argv) {
  CLI::App app{"Run the divsnav motor-controller firmware model on a SocketCAN interface."};
  std::string interface = "vcan0";
  int node_id = DIVSNAV_CAN_DEFAULT_NODE_ID;
  double duration_s = 0.0;
  bool verbose = false;
  divsnav::firmware::FirmwareModelConfig fw;
  app.add_option("-i,--interface", interface, "CAN interface (e.g. vcan0, can0)");
  app.add_option("-n,--node", node_id, "node id of the firmware")->check(CLI::Range(0, 63));
  app.add_option("-d,--duration-s", duration_s,
                 "stop after this many seconds (0: run until signalled)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--command-timeout-s", fw.command_timeout_s, "deadman timeout at boot, s")
      ->check(CLI::Range(0.01, 5.0));
  app.add_option("--max-velocity", fw.max_velocity_rad_s, "wheel velocity limit, rad/s")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-accel", fw.max_accel_rad_s2, "wheel acceleration limit, rad/s^2")
      ->check(CLI::PositiveNumber);
  app.add_option("--time-constant-s", fw.speed_loop_time_constant_s,
                 "first-order wheel response, s (0: ideal)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("-v,--verbose", verbose, "print state changes and once a second the wheel state");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "divs-fwsim: " << e.what() << '\n';
    return 2;
  }
  fw.node_id = static_cast<std::uint8_t>(node_id);

  divsnav::hw::SocketCanConfig bus_config;
  bus_config.interface = interface;
  bus_config.filters = {{divsnav_can_id(static_cast<std::uint32_t>(node_id), 0), 0x7E0, false}};
  bus_config.error_frames = false;
  divsnav::hw::SocketCanBus bus(bus_config);
  if (bus.configure() != divsnav::hw::Status::kOk || bus.activate() != divsnav::hw::Status::kOk) {
    std::cerr << "divs-fwsim: " << bus.lastError() << '\n';
    return 2;
  }

  struct sigaction sa {};
  sa.sa_handler = onSignal;
  (void)sigaction(SIGINT, &sa, nullptr);
  (void)sigaction(SIGTERM, &sa, nullptr);

  divsnav::firmware::FirmwareModel model(fw);
  const std::int64_t tick_ns = 1'000'000;
  const std::int64_t start = divsnav::common::monotonicNowNs();
  const auto end = duration_s > 0 ? start + static_cast<std::int64_t>(duration_s * 1e9) : INT64_MAX;
  std::int64_t next_tick = start + tick_ns;
  std::int64_t model_ns = start;
  std::int64_t next_report = start + 1'000'000'000;
  std::uint8_t last_state = 0xFF;
  std::uint64_t bus_failures = 0;
  if (verbose) {
    std::cerr << "divs-fwsim: node " << node_id << " on " << interface << '\n';
  }

  // Advances the model to \a t_ns (CLOCK_MONOTONIC) and sends what it transmitted.
  auto advanceTo = [&](std::int64_t t_ns) {
    if (t_ns > model_ns) {
      model.step(static_cast<double>(t_ns - model_ns) * 1e-9);
      model_ns = t_ns;
    }
    divsnav::hw::CanFrame out;
    while (model.popTransmit(out)) {
      if (bus.write(out) == divsnav::hw::Status::kError) {
        ++bus_failures;
      }
    }
  };

  while (!g_stop && divsnav::common::monotonicNowNs() < end) {
    // Take every frame that arrives until the next tick is due; each acts at its receive
    // time, so a stalled process (or a slow guest) replays them with their real spacing
    // instead of tripping the deadman.
    for (;;) {
      const std::int64_t now = divsnav::common::monotonicNowNs();
      const int wait_ms =
          static_cast<int>(std::max<std::int64_t>(0, (next_tick - now) / 1'000'000));
      divsnav::hw::CanFrame frame;
      const auto s = bus.read(frame, wait_ms);
      if (s == divsnav::hw::Status::kOk) {
        advanceTo(frame.timestamp_ns);
        model.receive(frame);
        continue;
      }
      if (s == divsnav::hw::Status::kError) {
        ++bus_failures;
      }
      break;
    }
    const timespec ts{static_cast<time_t>(next_tick / 1'000'000'000),
                      static_cast<long>(next_tick % 1'000'000'000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    const std::int64_t now = divsnav::common::monotonicNowNs();
    advanceTo(now);
    next_tick = std::max(next_tick + tick_ns, now);
    if (bus_failures > 1000) {
      std::cerr << "divs-fwsim: bus keeps failing: " << bus.lastError() << '\n';
      return 1;
    }
    if (verbose && model.state() != last_state) {
      last_state = model.state();
      std::cerr << "divs-fwsim: state " << stateName(last_state) << ", errors 0x" << std::hex
                << std::setw(2) << std::setfill('0') << static_cast<unsigned>(model.errorBits())
                << std::dec << std::setfill(' ') << '\n';
    }
    if (verbose && now >= next_report) {
      next_report += 1'000'000'000;
      std::cerr << std::fixed << std::setprecision(3) << "divs-fwsim: wheels "
                << model.wheelVelocity().left << " / " << model.wheelVelocity().right << " rad/s, "
                << model.wheelAngle().left << " / " << model.wheelAngle().right << " rad"
                << std::defaultfloat << '\n';
    }
  }
  return 0;
}

}  // namespace

// The edge: an exception run() lets through (CLI11, std::bad_alloc) becomes one line and exit
// status 1 rather than std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "divs-fwsim: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "divs-fwsim: unknown exception\n";
  }
  return 1;
}
