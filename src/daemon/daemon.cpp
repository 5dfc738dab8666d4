#include "divsnav/daemon/daemon.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <filesystem>
#include <thread>
#include <utility>
#include <vector>

#include "command_loop.h"
#include "daemon_channels.h"
#include "device_threads.h"
#include "divsnav/common/clock.h"
#include "divsnav/common/cpu_affinity.h"
#include "divsnav/common/thread_start.h"
#include "divsnav/daemon/control_server.h"
#include "divsnav/daemon/route_store.h"
#include "divsnav/hardware/wheel_command_sender.h"
#include "estimation_worker.h"
#include "flight_recorder.h"
#include "parallel_worker.h"
#include "realtime.h"
#include "route_recorder.h"
#include "service_monitor.h"
#include "supervisor.h"

namespace divsnav::daemon {

namespace {

nav::RouteParams routeParams(const DaemonSettings& s) {
  nav::RouteParams p;
  p.divs = s.divs;
  p.ground = s.nav.ground;
  p.width = s.frame_width;
  p.height = s.frame_height;
  return p;
}

}  // namespace

/// Everything divsd owns, in the order it is built; threads last, so they stop first.
// NOLINTNEXTLINE(clang-analyzer-optin.performance.Padding): members in construction order.
class DaemonImpl {
 public:
  DaemonImpl(const DaemonImpl&) = delete;
  DaemonImpl& operator=(const DaemonImpl&) = delete;
  DaemonImpl(DaemonImpl&&) = delete;
  DaemonImpl& operator=(DaemonImpl&&) = delete;
  DaemonImpl(DaemonSettings settings, DaemonPaths paths, DaemonDevices devices)
      : settings_(std::move(settings)),
        paths_(std::move(paths)),
        devices_(devices),
        store_(paths_.routesDir()),
        recorder_(store_, routeParams(settings_), settings_.camera_hfov_deg, settings_.checkpoint_m,
                  settings_.max_route_frames),
        sender_(*devices.bus, settings_.link, settings_.geometry),
        routes_{slots_.data(), &slots_[1]},
        command_(channels_, *devices.clock, sender_, routes_),
        estimation_(channels_, *devices.clock, pool_, routes_, recorder_),
        supervisor_(settings_, channels_, *devices.clock, store_, recorder_, slots_, health_,
                    devices.sim, &flight_),
        server_(supervisor_),
        service_(channels_, health_, recorder_.heartbeat(), devices.button != nullptr) {}

  std::optional<std::string> start();
  int run();
  ~DaemonImpl() { stopThreads(); }
  void requestStop() {
    stop_requested_.store(true, std::memory_order_release);
    server_.requestStop();
  }
  void requestLogDump() { dump_requested_.store(true, std::memory_order_release); }

 private:
  /// \a time_critical: pinned to RealtimeSettings::time_critical_cpu when that is set.
  template <typename F>
  std::thread makeThread(const char* name, int priority, bool time_critical, F&& body);
  template <typename F>
  void spawn(const char* name, int priority, bool time_critical, F&& body) {
    threads_.push_back(makeThread(name, priority, time_critical, std::forward<F>(body)));
  }
  void stopThreads();
  void openFlightLog();
  void dumpOnSignal();

  DaemonSettings settings_;
  DaemonPaths paths_;
  DaemonDevices devices_;
  Channels channels_;
  FramePool pool_;
  DeviceHealthSet health_;
  RouteStore store_;
  RouteRecorder recorder_;
  hw::WheelCommandSender sender_;
  std::array<nav::Route, 2> slots_;
  std::array<const nav::Route*, 2> routes_;
  CommandLoop command_;
  EstimationWorker estimation_;
  FlightRecorder flight_;
  Supervisor supervisor_;
  ControlServer server_;
  ServiceMonitor service_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> recorder_stop_{false};
  std::atomic<bool> flight_stop_{false};
  std::atomic<bool> dump_requested_{false};
  std::thread flight_thread_;
  std::vector<std::thread> threads_;
  // The estimation stage's second thread: stopped after the estimation thread has ended.
  ParallelWorker parallel_;
  std::atomic<bool> parallel_stop_{false};
  std::thread parallel_thread_;
  std::thread recorder_thread_;
  std::thread led_thread_;
  hw::LedPattern led_pattern_{settings_.led_slow_blink_hz, settings_.led_fast_blink_hz};
  DeviceHealth led_health_;
  bool bus_open_ = false;
};

template <typename F>
std::thread DaemonImpl::makeThread(const char* name, int priority, bool time_critical, F&& body) {
  const bool realtime = settings_.realtime.enabled && priority > 0;
  const int cpu = time_critical ? settings_.realtime.time_critical_cpu : -1;
  // Named, pinned and scheduled before this returns: once start() has returned (and the
  // control socket answers) every thread is what it will be, not still "divsd".
  return common::startThread(
      [name, priority, realtime, cpu] {
        if (cpu >= 0 && !common::pinCurrentThread(cpu)) {
          spdlog::warn("thread {}: cannot pin it to CPU {}", name, cpu);
        }
        if (realtime) {
          const std::string warning = makeRealtime(name, priority);
          if (!warning.empty()) {
            // Before the loop starts: a log call here is not on the real-time path.
            spdlog::warn("{}", warning);
          }
        } else {
          nameThread(name);
        }
      },
      [body = std::forward<F>(body)]() mutable {
        markRealtimeThread();  // after the set-up's hand-over, which allocates
        body();
      });
}

std::optional<std::string> DaemonImpl::start() {
  if (devices_.camera == nullptr || devices_.bus == nullptr || devices_.clock == nullptr) {
    return "divsd needs a camera, a CAN bus and a clock";
  }
  if (auto e = store_.open()) {
    return *e;
  }
  // What a save killed halfway left behind (before any save of ours can be in progress).
  if (const std::size_t n = store_.removeLeftovers(); n > 0) {
    spdlog::info("route store: removed {} temporary file(s) of an interrupted save", n);
  }
  if (settings_.control_socket_fd >= 0) {
    const int fd = std::exchange(settings_.control_socket_fd, -1);  // the server owns it now
    if (auto e = server_.adopt(fd)) {
      return *e;
    }
  } else if (auto e = server_.listen(paths_.socket())) {
    return *e;
  }
  if (devices_.bus->configure() != hw::Status::kOk || devices_.bus->activate() != hw::Status::kOk) {
    return "CAN bus: " + devices_.bus->lastError();
  }
  bus_open_ = true;
  // Everything the real-time threads use is allocated here, before they start.
  pool_.allocate(settings_.frame_width, settings_.frame_height);
  for (std::uint8_t i = 0; i < kFramePoolSize; ++i) {
    (void)channels_.free_frames.tryPush(i);
  }
  CommandLoopConfig loop;
  loop.period_ns = settings_.period_ns;
  loop.limits = settings_.limits;
  loop.auto_recover = settings_.auto_recover;
  loop.divs = settings_.divs;
  loop.nav = settings_.nav;
  loop.test_freeze_after_ns =
      static_cast<std::int64_t>(settings_.test_freeze_command_loop_after_s * 1e9);
  if (loop.test_freeze_after_ns > 0) {
    spdlog::warn("TEST ONLY: the command loop freezes {:.1f} s after the start",
                 settings_.test_freeze_command_loop_after_s);
  }
  if (auto e = command_.configure(loop)) {
    return *e;
  }
  if (auto e = estimation_.configure(settings_.divs, settings_.nav, settings_.max_route_frames,
                                     25'000'000)) {
    return *e;
  }
  if (auto e = nav::validate(settings_.start_check, settings_.camera_hfov_deg)) {
    return *e;
  }
  estimation_.setStartViews(settings_.camera_hfov_deg);
  for (nav::Route& slot : slots_) {
    slot.reserve(settings_.max_route_frames, settings_.divs.bins, settings_.nav.ground.bins);
  }
  if (settings_.realtime.enabled) {
    const std::string warning = lockMemory();
    if (!warning.empty()) {
      spdlog::warn("{}", warning);
    }
  }
  // The firmware's deadman: it stops the wheels when our set-points stop for this long.
  if (sender_.transmitter().sendCommandTimeout(settings_.command_timeout_ms) != hw::Status::kOk) {
    spdlog::warn("could not set the firmware's command timeout: {}",
                 devices_.bus->lastWriteError());
  }
  recorder_thread_ = common::startThread([] { nameThread("divsd-recorder"); },
                                         [this] { recorder_.run(recorder_stop_); });
  openFlightLog();
  const RealtimeSettings& rt = settings_.realtime;
  spawn("divsd-command", rt.command, true, [this] { command_.run(); });
  spawn("divsd-can-rx", rt.can_receive, true, [this] {
    runCanReceive(channels_, *devices_.bus, *devices_.clock, settings_.link,
                  nav::WheelOdometryConfig{settings_.geometry}, health_.can,
                  flight_.enabled() ? &flight_.canQueue() : nullptr);
  });
  // The image's and the floor's pieces of an estimation step run on two threads at the
  // estimation priority: a frame's latency is the longer piece, not the sum.
  parallel_thread_ = makeThread("divsd-estimate2", rt.estimation, false,
                                [this] { parallel_.run(parallel_stop_); });
  estimation_.setParallelRunner(&parallel_);
  spawn("divsd-estimate", rt.estimation, false, [this] { estimation_.run(); });
  spawn("divsd-capture", rt.capture, true, [this] {
    // A camera open but silent for twice the stale limit (at least a second) is reopened.
    const std::int64_t stall_reopen_ns =
        std::max<std::int64_t>(2 * settings_.limits.camera_stale_ns, 1'000'000'000);
    runCapture(channels_, *devices_.camera, *devices_.clock, pool_, health_.camera, 100,
               stall_reopen_ns, &parallel_);
  });
  if (devices_.button != nullptr) {
    spawn("divsd-button", rt.button, true,
          [this] { runButton(channels_, *devices_.button, health_.button); });
  }
  if (devices_.led != nullptr) {
    led_thread_ = common::startThread(
        [] { nameThread("divsd-led"); },
        [this] { runStatusLed(channels_, *devices_.led, led_pattern_, led_health_); });
  }
  supervisor_.begin();
  service_.begin(common::monotonicNowNs());
  spdlog::info("divsd running: socket {}{}, routes in {}", paths_.socket().string(),
               server_.path().empty() ? " (from systemd)" : "", paths_.routesDir().string());
  return std::nullopt;
}

void DaemonImpl::openFlightLog() {
  const DaemonSettings::FlightLog& f = settings_.flight_log;
  if (!f.enabled) {
    spdlog::info("flight recorder off ([log] flight_recorder = false)");
    return;
  }
  log::SegmentedFlightLogOptions options;
  options.directory = paths_.logs_dir;
  options.keep_ns = f.keep_ns;
  options.quota_bytes = f.quota_bytes;
  options.segment_duration_ns = f.segment_ns;
  options.segment_max_bytes = std::max<std::uint64_t>(f.quota_bytes / 8, 1u << 20);
  options.writer.fsync_on_close = true;  // a finalized segment survives a power loss
  log::FlightLogMetadata metadata;
  for (const auto& [name, map] : f.metadata) {
    metadata.emplace_back(name, log::McapStringMap(map.begin(), map.end()));
  }
  if (auto e = flight_.open(options, std::move(metadata), devices_.clock->nowNs())) {
    // The robot does not need its log to drive: run without, and say so.
    spdlog::error("flight recorder off: {}", *e);
    return;
  }
  log::FrameLogging frames;
  frames.thumbnail_step = f.thumbnail_step;
  frames.change_image_every = f.change_image_every;
  flight_.estimationQueue().setFrameLogging(frames);
  estimation_.setFlightLog(&flight_.estimationQueue(),
                           f.change_image_every > 0 ? f.change_image_step : 0);
  command_.setFlightLog(&flight_.commandQueue());
  flight_thread_ = common::startThread([] { nameThread("divsd-log"); },
                                       [this] { flight_.run(flight_stop_, *devices_.clock); });
  spdlog::info("flight recorder: {}", paths_.logs_dir.string());
}

void DaemonImpl::dumpOnSignal() {
  if (!dump_requested_.exchange(false, std::memory_order_acq_rel)) {
    return;
  }
  const std::filesystem::path dir = paths_.logs_dir / "dumps";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::filesystem::path out = dir / ("divsd-" + log::utcFileStamp() + ".mcap");
  const LogDumpResult r = flight_.dump(out, 0, 120'000);
  if (r.ok) {
    spdlog::info("SIGUSR1: flight log dumped to {} ({} segments)", out.string(), r.segments);
  } else {
    spdlog::error("SIGUSR1: no flight log dump: {}", r.error);
  }
}

void DaemonImpl::stopThreads() {
  channels_.stop.store(true, std::memory_order_release);
  channels_.command_bell.ring();
  channels_.estimation_bell.ring();
  for (std::thread& t : threads_) {
    if (t.joinable()) {
      t.join();
    }
  }
  threads_.clear();
  parallel_stop_.store(true, std::memory_order_release);
  parallel_.wake();
  if (parallel_thread_.joinable()) {
    parallel_thread_.join();
  }
  if (led_thread_.joinable()) {
    led_thread_.join();
  }
  recorder_stop_.store(true, std::memory_order_release);
  if (recorder_thread_.joinable()) {
    recorder_thread_.join();
  }
  // Last: every producer has ended, so what they queued is in the final segment.
  flight_stop_.store(true, std::memory_order_release);
  if (flight_thread_.joinable()) {
    flight_thread_.join();
  }
  if (bus_open_) {
    (void)devices_.bus->deactivate();
    devices_.bus->cleanup();
    bus_open_ = false;
  }
}

int DaemonImpl::run() {
  while (!stop_requested_.load(std::memory_order_acquire)) {
    (void)server_.runOnce(20);
    supervisor_.poll();
    dumpOnSignal();
    service_.poll(supervisor_, common::monotonicNowNs());
  }
  service_.stopping();
  spdlog::info("stopping: the robot stops, a teach in progress is kept as interrupted");
  supervisor_.shutdown();
  stopThreads();
  server_.close();
  spdlog::info("divsd stopped");
  return 0;
}

Daemon::Daemon(DaemonSettings settings, DaemonPaths paths, DaemonDevices devices)
    : impl_(std::make_unique<DaemonImpl>(std::move(settings), std::move(paths), devices)) {}

Daemon::~Daemon() = default;

std::optional<std::string> Daemon::start() {
  return impl_->start();
}

int Daemon::run() {
  return impl_->run();
}

void Daemon::requestStop() {
  impl_->requestStop();
}

void Daemon::requestLogDump() {
  impl_->requestLogDump();
}

}  // namespace divsnav::daemon
