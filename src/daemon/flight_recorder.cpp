#include "flight_recorder.h"

#include <spdlog/spdlog.h>

#include <array>
#include <charconv>
#include <chrono>
#include <cstring>
#include <system_error>
#include <thread>
#include <vector>

#include "divsnav/log/mcap_reader.h"

namespace divsnav::daemon {

namespace {

// Queue sizes: what a second of the log thread stalling on the disk must hold. The estimation
// thread's records carry a thumbnail each (160 × 120 at the default step: 19 KB).
constexpr std::size_t kEstimationQueueBytes = std::size_t{8} << 20;
constexpr std::size_t kCommandQueueBytes = std::size_t{1} << 20;
constexpr std::size_t kCanQueueBytes = std::size_t{2} << 20;
constexpr std::size_t kControlQueueBytes = std::size_t{64} << 10;
constexpr auto kPollPeriod = std::chrono::milliseconds(20);

}  // namespace

FlightRecorder::FlightRecorder()
    : estimation_(kEstimationQueueBytes),
      command_(kCommandQueueBytes),
      can_(kCanQueueBytes),
      control_(kControlQueueBytes) {}

std::optional<std::string> FlightRecorder::open(const log::SegmentedFlightLogOptions& options,
                                                log::FlightLogMetadata metadata,
                                                std::int64_t now_ns) {
  if (auto e = log_.open(options, std::move(metadata), now_ns)) {
    return e;
  }
  enabled_.store(true, std::memory_order_release);
  return std::nullopt;
}

namespace {

// The route record as a metadata record: the segments of a run say which route it was.
log::McapStringMap routeMetadata(const msg::RouteEvent& r) {
  // printf's %.3f, which std::to_chars with a precision is specified to equal.
  std::array<char, 400> buffer{};
  const std::to_chars_result written = std::to_chars(buffer.data(), buffer.data() + buffer.size(),
                                                     r.length_m, std::chars_format::fixed, 3);
  const std::string length(buffer.data(), written.ec == std::errc{} ? written.ptr : buffer.data());
  return {{"event", std::string(msg::toString(r.kind))},
          {"route", std::string(r.route, strnlen(r.route, sizeof r.route))},
          {"frames", std::to_string(r.frames)},
          {"length_m", length},
          {"complete", r.complete ? "true" : "false"},
          {"timestamp_ns", std::to_string(r.timestamp_ns)}};
}

}  // namespace

void FlightRecorder::handle(std::span<const std::byte> record, std::int64_t now_ns) {
  log::RecordHeader header;
  if (record.size() >= sizeof(header)) {
    std::memcpy(&header, record.data(), sizeof(header));
    if (header.type == log::RecordType::kModeChange &&
        record.size() == sizeof(header) + sizeof(msg::ModeChange)) {
      msg::ModeChange change;
      std::memcpy(&change, record.data() + sizeof(header), sizeof(change));
      // The whole current teach or replay is kept whatever its length (paused and fault
      // belong to the run they interrupt).
      const bool in_run = change.to != msg::Mode::kIdle;
      if (in_run && !run_active_) {
        log_.markRunStart();
      } else if (!in_run && run_active_) {
        log_.markRunEnd();
      }
      run_active_ = in_run;
    } else if (header.type == log::RecordType::kRouteEvent &&
               record.size() == sizeof(header) + sizeof(msg::RouteEvent)) {
      msg::RouteEvent route;
      std::memcpy(&route, record.data() + sizeof(header), sizeof(route));
      log_.setMetadata("route", routeMetadata(route), now_ns);
    }
  }
  log_.write(record, now_ns);
}

bool FlightRecorder::drain(std::int64_t now_ns) {
  bool any = false;
  for (log::FlightRecordQueue* queue : {&control_, &command_, &can_, &estimation_}) {
    std::span<const std::byte> record;
    // At most a bounded batch per queue per turn, so one busy queue cannot starve the others.
    for (int i = 0; i < 4096 && queue->peek(record); ++i) {
      handle(record, now_ns);
      queue->pop();
      any = true;
    }
  }
  return any;
}

LogDumpResult FlightRecorder::dumpNow(std::int64_t now_ns) {
  LogDumpResult result;
  const std::vector<std::filesystem::path> segments = log_.finalize(now_ns);
  if (segments.empty()) {
    result.error = "the flight recorder has no finalized segment to dump";
    return result;
  }
  std::filesystem::path out;
  std::uint64_t since_ns = 0;
  {
    const std::lock_guard lock(mutex_);
    out = dump_out_;
    since_ns = dump_since_ns_;
  }
  if (auto e = log::mergeMcapFiles(segments, out, since_ns)) {
    result.error = *e;
    return result;
  }
  result.ok = true;
  result.segments = segments.size();
  return result;
}

void FlightRecorder::run(const std::atomic<bool>& stop, hw::Clock& clock) {
  running_.store(true, std::memory_order_release);
  std::string last_error;
  while (!stop.load(std::memory_order_acquire)) {
    const std::int64_t now_ns = clock.nowNs();
    const bool busy = drain(now_ns);
    log_.tick(now_ns);
    bool dump = false;
    {
      const std::lock_guard lock(mutex_);
      dump = dump_requested_;
      dump_requested_ = false;
    }
    if (dump) {
      (void)drain(now_ns);  // what came before the request is in the dump
      LogDumpResult result = dumpNow(now_ns);
      const std::lock_guard lock(mutex_);
      dump_result_ = std::move(result);
      dump_done_id_ = dump_request_id_;
      done_.notify_all();
    }
    const log::FlightLogStatus status = log_.status();
    if (status.error != last_error) {
      if (!status.error.empty()) {
        // The robot drives on: the log is what is lost, and it says so once per new error.
        spdlog::error("flight recorder: {} (the robot is not affected; retrying)", status.error);
      } else {
        spdlog::info("flight recorder writing again");
      }
      last_error = status.error;
    }
    {
      const std::lock_guard lock(mutex_);
      status_ = status;
    }
    if (!busy) {
      std::this_thread::sleep_for(kPollPeriod);
    }
  }
  (void)drain(clock.nowNs());
  log_.close();
  {
    const std::lock_guard lock(mutex_);
    status_ = log_.status();
  }
  running_.store(false, std::memory_order_release);
}

LogDumpResult FlightRecorder::dump(const std::filesystem::path& out, std::uint64_t since_ns,
                                   int timeout_ms) {
  if (!enabled()) {
    return LogDumpResult{false,
                         "the flight recorder is off ([log] flight_recorder = false, or "
                         "its directory was unusable at start)",
                         0};
  }
  std::unique_lock lock(mutex_);
  dump_out_ = out;
  dump_since_ns_ = since_ns;
  if (!running_.load(std::memory_order_acquire)) {
    lock.unlock();
    return dumpNow(0);
  }
  const std::uint64_t id = ++dump_request_id_;
  dump_requested_ = true;
  if (!done_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                      [&] { return dump_done_id_ >= id; })) {
    return LogDumpResult{false, "the flight recorder did not finish the dump in time", 0};
  }
  return dump_result_;
}

log::FlightLogStatus FlightRecorder::status() const {
  const std::lock_guard lock(mutex_);
  return status_;
}

std::uint64_t FlightRecorder::dropped() const {
  return estimation_.dropped() + command_.dropped() + can_.dropped() + control_.dropped();
}

}  // namespace divsnav::daemon
