#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "divsnav/hardware/can_bus.h"

namespace divsnav::hw {

/// \brief A receive filter: a frame passes when (frame id & mask) == (id & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;  ///< match 29-bit ids (otherwise 11-bit ids only)
};

/// \brief Settings of the SocketCAN backend (parsed by the caller, no I/O here).
struct SocketCanConfig {
  std::string interface = "can0";  ///< network interface name, e.g. "can0", "vcan0"
  /// Receive filters (at most kMaxFilters); empty: every data frame is received.
  std::vector<CanFilter> filters;
  /// Receive error frames (bus-off, controller problems, …) as CanFrame::error frames.
  bool error_frames = true;
  /// Kernel receive buffer, bytes (SO_RCVBUF; 0: the system default). Frames that do not
  /// fit are dropped by the kernel and counted in SocketCanStats::rx_dropped.
  int receive_buffer_bytes = 0;
  /// While disconnected, how often read()/write() look whether the interface is back, ms.
  int reopen_interval_ms = 100;
};

/// \brief Event counters of a SocketCanBus (monotonic over the object's life). rx_*, bus_off,
/// controller_problems, disconnects and reopens are counted by the receiving role (read()),
/// tx_* by the transmitting role (write()).
struct SocketCanStats {
  std::uint64_t rx_frames = 0;        ///< data frames returned by read()
  std::uint64_t rx_error_frames = 0;  ///< error frames returned by read()
  std::uint64_t rx_dropped =
      0;  ///< kernel drops (queue full), as of the last frame read (SO_RXQ_OVFL)
  std::uint64_t bus_off = 0;              ///< error frames with CAN_ERR_BUSOFF
  std::uint64_t controller_problems = 0;  ///< error frames with CAN_ERR_CRTL
  std::uint64_t tx_frames = 0;            ///< frames handed to the kernel
  std::uint64_t tx_deferred = 0;          ///< writes kept back because the queue was full
  std::uint64_t tx_replaced = 0;          ///< kept-back frames overwritten by a newer one, same id
  std::uint64_t tx_dropped = 0;           ///< frames lost (all deferral slots taken)
  std::uint64_t disconnects = 0;          ///< times the interface went down or away
  std::uint64_t reopens = 0;              ///< times the socket was reopened after that
};

/// \brief divsnav::hw::CanBus on a Linux SocketCAN raw socket (CAN_RAW).
///
/// State machine (Lifecycle, see status.h):
///   unconfigured →configure()→ inactive →activate()→ active →deactivate()→ inactive
///   →cleanup()→ unconfigured.
/// configure() opens and binds the raw socket, installs the filters and the error mask and
/// turns on kernel receive timestamps; frames are accepted by read()/write() only while active.
/// configure() returns kDisconnected when the interface does not exist or is down (try again
/// later) and kError for anything else (no CAN support, bad name, too many filters).
///
/// Two roles on one socket. read() is the receiving role, write() the transmitting role; they
/// keep separate state (receive: reconnection, timestamps, rx counters, lastError(); transmit:
/// the kept-back frames, tx counters, lastWriteError()) and share only the socket, so one
/// thread may read while another writes, concurrently (the kernel's send and receive on one
/// socket from two threads are safe). Both roles use the one CAN_RAW socket, on purpose: the
/// kernel does not hand a CAN_RAW socket its own transmissions (CAN_RAW_RECV_OWN_MSGS is left
/// off) but does loop them back to every other socket on the host, so with one socket the
/// receiving role never sees the daemon's own SET_WHEEL_VELOCITY (it would take it for
/// another commander, see MotorControllerReceiver), while it does see those of any other
/// socket or process on the host and of every other node on the bus.
///
/// Transmit never blocks. When the kernel's queue is full (ENOBUFS, EAGAIN) the frame is kept
/// in one of kPendingSlots slots, one per CAN id: a newer frame with the same id replaces the
/// kept one, so only the latest set-point goes out, and kept frames are sent, oldest first,
/// at the start of the next write() (the command loop writes every period). write() returns
/// kOk for a kept frame. (vcan never fills up; tests/hardware/test_can_socketcan_bus.cpp
/// drives this path on a socketpair.)
///
/// Interface down (ENETDOWN) or gone (ENODEV, ENXIO): the call that notices returns
/// kDisconnected at once; a write() that notices drops the kept-back frames (stale set-points
/// never go out after an outage) and tells the receiving role. Reconnecting is the receiving
/// role's job (the CAN receive thread reads all the time): every reopen_interval_ms read()
/// looks whether the interface is up again; when it is, a new socket is opened and bound with
/// the same settings (a re-created interface's new index is found) and put in place of the
/// old one behind the same descriptor number with dup2(), atomically, so a write() in flight
/// uses either; frames kept back before that are dropped. While disconnected, write() fails
/// at once and read() waits its whole timeout (looking meanwhile) before it returns
/// kDisconnected, so a caller's loop never spins.
///
/// Receive timestamps come from the kernel (SO_TIMESTAMPNS, CLOCK_REALTIME) and are moved
/// onto CLOCK_MONOTONIC with the offset between the two clocks read at each receive (a
/// realtime clock step shifts only the frames queued across it); they never go backwards
/// from one frame to the next and never lie in the future.
///
/// Real-time safety: read() and write() make syscalls only (no allocation, lock or log);
/// error texts are written into storage reserved at construction. configure() and the reopen
/// path allocate nothing either but do several syscalls. Thread safety: at most one thread
/// calls read() (and lastError()) and at most one thread calls write() (and
/// lastWriteError()), concurrently or not; the lifecycle calls, stats() and pendingCount()
/// only while neither runs (or stats() per field from the role that counts it).
class SocketCanBus final : public CanBus {
 public:
  static constexpr std::size_t kMaxFilters = 16;
  static constexpr std::size_t kPendingSlots = 8;

  /// \brief Keeps \a config; no I/O.
  explicit SocketCanBus(SocketCanConfig config);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;
  SocketCanBus(SocketCanBus&&) = delete;
  SocketCanBus& operator=(SocketCanBus&&) = delete;

  [[nodiscard]] Status configure() override;
  [[nodiscard]] Status activate() override;
  /// \brief Waits up to \a timeout_ms for a data or error frame. Real-time safe.
  [[nodiscard]] Status read(CanFrame& frame, int timeout_ms) override;
  /// \brief Sends \a frame, or keeps it for later when the queue is full. Real-time safe.
  [[nodiscard]] Status write(const CanFrame& frame) override;
  [[nodiscard]] Status deactivate() override;
  void cleanup() override;
  /// \brief The receiving role's (and the lifecycle calls') last error. Receiving thread.
  [[nodiscard]] const std::string& lastError() const override { return error_; }
  /// \brief The transmitting role's last error. Transmitting thread.
  [[nodiscard]] const std::string& lastWriteError() const override { return write_error_; }

  /// \brief Like configure(), but adopts \a fd, an already connected datagram socket carrying
  /// struct can_frame records (socket activation, or a socketpair in tests); no bind, no
  /// filters, and no reopen (a disconnect stays one). Takes ownership of \a fd.
  [[nodiscard]] Status configureWithSocket(int fd);

  [[nodiscard]] const SocketCanStats& stats() const { return stats_; }
  [[nodiscard]] Lifecycle lifecycle() const { return lifecycle_; }
  /// \brief Frames currently kept back for transmission.
  [[nodiscard]] std::size_t pendingCount() const { return pending_count_; }

 private:
  [[nodiscard]] Status openSocket();
  void closeSocket();
  [[nodiscard]] Status fail(Status status, const char* what, int err);
  [[nodiscard]] Status failWrite(Status status, const char* what, int err);
  [[nodiscard]] Status failInto(std::string& into, Status status, const char* what, int err) const;
  [[nodiscard]] Status disconnected(const char* what, int err);
  [[nodiscard]] Status writeDisconnected(const char* what, int err);
  void dropPending();
  [[nodiscard]] Status ensureConnected();
  [[nodiscard]] bool interfaceUp(int fd) const;
  /// Sends one frame now: kOk, kTimeout (queue full), kDisconnected or kError.
  [[nodiscard]] Status sendNow(const CanFrame& frame);
  [[nodiscard]] Status flushPending();
  [[nodiscard]] bool keep(const CanFrame& frame);

  // Set by the lifecycle calls only (no role runs then).
  SocketCanConfig config_;
  int fd_ = -1;  ///< stable while active: a reopen replaces the socket behind it (dup2)
  bool adopted_ = false;
  Lifecycle lifecycle_ = Lifecycle::kUnconfigured;
  // Receiving role.
  bool connected_ = false;
  std::int64_t next_reopen_ns_ = 0;
  std::int64_t last_stamp_ns_ = 0;
  std::uint64_t rx_overflow_base_ = 0;  ///< rx_dropped before the current socket was opened
  std::string error_;
  // Transmitting role.
  std::array<CanFrame, kPendingSlots> pending_{};
  std::size_t pending_count_ = 0;
  std::uint32_t write_generation_ = 0;  ///< socket_generation_ the kept frames were sent under
  std::string write_error_;
  // Between the roles: receive counts reopens, transmit reports a disconnect it saw.
  std::atomic<std::uint32_t> socket_generation_{0};
  std::atomic<bool> write_saw_disconnect_{false};
  // Fields partitioned by role (see SocketCanStats).
  SocketCanStats stats_;
};

}  // namespace divsnav::hw
