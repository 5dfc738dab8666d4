#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>

#include "divsnav/hardware/clock.h"
#include "divsnav/log/flight_log.h"
#include "divsnav/log/flight_record.h"

namespace divsnav::daemon {

/// \brief The outcome of a log dump (divsctl dump-log, SIGUSR1).
struct LogDumpResult {
  bool ok = false;
  std::string error;           ///< why not, one sentence
  std::uint64_t segments = 0;  ///< segments merged
};

/// \brief divsd's flight recorder (DESIGN.md §3): the real-time threads queue records
/// (log::FlightRecordQueue, one per producer thread: lock-free, no allocation, a full queue
/// drops and counts), and the log thread (run()) writes them to LOGS_DIR as a ring of
/// finalized MCAP segments (log::SegmentedFlightLog). Nothing it does can stop the robot: a
/// full disk or a slow disk only loses log records, reported in status().
class FlightRecorder {
 public:
  FlightRecorder();

  /// \brief The producers' queues: the estimation thread, the command loop, the CAN receive
  /// thread and the control thread, each the only writer of its own.
  log::FlightRecordQueue& estimationQueue() { return estimation_; }
  log::FlightRecordQueue& commandQueue() { return command_; }
  log::FlightRecordQueue& canQueue() { return can_; }
  log::FlightRecordQueue& controlQueue() { return control_; }

  /// \brief Opens the segment ring (before the threads start).
  /// \return why the log directory is unusable (divsd then runs without a flight recorder).
  [[nodiscard]] std::optional<std::string> open(const log::SegmentedFlightLogOptions& options,
                                                log::FlightLogMetadata metadata,
                                                std::int64_t now_ns);
  /// \brief The log thread: writes until \a stop, then drains the queues and finalizes.
  void run(const std::atomic<bool>& stop, hw::Clock& clock);
  /// \brief Finalizes the open segment and merges the segments (those with messages since
  /// \a since_ns) into \a out. Blocks the caller (the control thread) until the log thread
  /// has done it, at most \a timeout_ms; runs it itself when no log thread runs.
  [[nodiscard]] LogDumpResult dump(const std::filesystem::path& out, std::uint64_t since_ns,
                                   int timeout_ms);
  /// \brief The segment ring's state (a copy). Thread-safe.
  [[nodiscard]] log::FlightLogStatus status() const;
  /// \brief Records the queues dropped (the log thread fell behind). Thread-safe.
  [[nodiscard]] std::uint64_t dropped() const;
  /// \brief True once open() succeeded.
  [[nodiscard]] bool enabled() const { return enabled_.load(std::memory_order_acquire); }

 private:
  bool drain(std::int64_t now_ns);
  void handle(std::span<const std::byte> record, std::int64_t now_ns);
  LogDumpResult dumpNow(std::int64_t now_ns);

  log::FlightRecordQueue estimation_;
  log::FlightRecordQueue command_;
  log::FlightRecordQueue can_;
  log::FlightRecordQueue control_;
  log::SegmentedFlightLog log_;
  std::atomic<bool> enabled_{false};
  std::atomic<bool> running_{false};
  bool run_active_ = false;

  // control thread ↔ log thread (neither real-time): the dump request and the status copy.
  mutable std::mutex mutex_;
  std::condition_variable done_;
  bool dump_requested_ = false;
  std::uint64_t dump_request_id_ = 0;
  std::uint64_t dump_done_id_ = 0;
  std::filesystem::path dump_out_;
  std::uint64_t dump_since_ns_ = 0;
  LogDumpResult dump_result_;
  log::FlightLogStatus status_;
};

}  // namespace divsnav::daemon
