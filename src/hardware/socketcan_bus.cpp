#include "divsnav/hardware/socketcan_bus.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <utility>

#include "divsnav/common/clock.h"

namespace divsnav::hw {

namespace {

constexpr std::size_t kErrorCapacity = 256;

/// CLOCK_MONOTONIC − CLOCK_REALTIME, ns. The two clocks cannot be read at once: read
/// realtime, monotonic, realtime and keep the tightest bracket of three tries, so being
/// preempted between two reads (milliseconds in a loaded VM) does not skew the offset.
std::int64_t monotonicMinusRealtimeNs() {
  std::int64_t best_span = INT64_MAX;
  std::int64_t offset = 0;
  for (int i = 0; i < 3; ++i) {
    const std::int64_t r1 = common::realtimeNowNs();
    const std::int64_t m = common::monotonicNowNs();
    const std::int64_t r2 = common::realtimeNowNs();
    if (r2 - r1 < best_span) {
      best_span = r2 - r1;
      offset = m - (r1 + (r2 - r1) / 2);
    }
    if (best_span < 20'000) {
      break;  // 20 µs: good enough, the usual case on the first try
    }
  }
  return offset;
}

bool isDisconnect(int err) {
  return err == ENETDOWN || err == ENODEV || err == ENXIO || err == EPIPE || err == ECONNRESET ||
         err == ECONNREFUSED;
}

}  // namespace

SocketCanBus::SocketCanBus(SocketCanConfig config) : config_(std::move(config)) {
  // lastError() and lastWriteError() are written on the real-time path: reserve them now.
  error_.reserve(kErrorCapacity);
  write_error_.reserve(kErrorCapacity);
}

SocketCanBus::~SocketCanBus() {
  closeSocket();
}

Status SocketCanBus::fail(Status status, const char* what, int err) {
  return failInto(error_, status, what, err);
}

Status SocketCanBus::failWrite(Status status, const char* what, int err) {
  return failInto(write_error_, status, what, err);
}

Status SocketCanBus::failInto(std::string& into, Status status, const char* what, int err) const {
  char text[kErrorCapacity];
  char reason[96] = "";
  if (err != 0) {
    // GNU strerror_r: returns a pointer to a static or to \a reason; no allocation.
    const char* r = strerror_r(err, reason, sizeof reason);
    // A truncated message is intended: the text fits kErrorCapacity, without allocating.
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): snprintf into a fixed buffer.
    (void)std::snprintf(text, sizeof text, "socketcan %.*s: %s: %s", IFNAMSIZ,
                        config_.interface.c_str(), what, r);
  } else {
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): snprintf into a fixed buffer.
    (void)std::snprintf(text, sizeof text, "socketcan %.*s: %s", IFNAMSIZ,
                        config_.interface.c_str(), what);
  }
  into.assign(text);
  return status;
}

Status SocketCanBus::disconnected(const char* what, int err) {
  if (connected_) {
    ++stats_.disconnects;
    connected_ = false;
    next_reopen_ns_ = common::monotonicNowNs();
  }
  return fail(Status::kDisconnected, what, err);
}

Status SocketCanBus::writeDisconnected(const char* what, int err) {
  // Kept-back frames are stale by the time the interface returns: a set-point from before
  // the outage must never move the robot after it.
  dropPending();
  // The receiving side reopens the socket; tell it, in case it has not noticed yet (the
  // socket's pending error may have been taken by this send).
  write_saw_disconnect_.store(true, std::memory_order_relaxed);
  return failWrite(Status::kDisconnected, what, err);
}

void SocketCanBus::dropPending() {
  stats_.tx_dropped += pending_count_;
  pending_count_ = 0;
}

void SocketCanBus::closeSocket() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
  fd_ = -1;
  connected_ = false;
}

Status SocketCanBus::openSocket() {
  if (config_.interface.empty() || config_.interface.size() >= IFNAMSIZ) {
    return fail(Status::kError, "interface name must have 1 to 15 characters", 0);
  }
  if (config_.filters.size() > kMaxFilters) {
    return fail(Status::kError, "too many receive filters (at most 16)", 0);
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
  if (fd < 0) {
    return fail(Status::kError, "socket(PF_CAN)", errno);
  }
  // Closes the new socket on every failure below (the installed one is left alone).
  struct Closer {
    explicit Closer(int to_close) : fd(to_close) {}
    Closer(const Closer&) = delete;
    Closer& operator=(const Closer&) = delete;
    Closer(Closer&&) = delete;
    Closer& operator=(Closer&&) = delete;
    int fd;
    ~Closer() {
      if (fd >= 0) {
        ::close(fd);
      }
    }
  } guard{fd};

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, config_.interface.c_str(), config_.interface.size());
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl(2) is a variadic C API.
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int err = errno;
    return fail(err == ENODEV ? Status::kDisconnected : Status::kError, "no such interface", err);
  }
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-union-access): kernel ABI union, no variant.
  const int ifindex = ifr.ifr_ifindex;

  if (!config_.filters.empty()) {
    std::array<can_filter, kMaxFilters> filters{};
    for (std::size_t i = 0; i < config_.filters.size(); ++i) {
      const CanFilter& f = config_.filters[i];
      if (f.extended) {
        filters[i].can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
        filters[i].can_mask = (f.mask & CAN_EFF_MASK) | CAN_EFF_FLAG;
      } else {
        filters[i].can_id = f.id & CAN_SFF_MASK;
        filters[i].can_mask = (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG;
      }
    }
    const auto size = static_cast<socklen_t>(sizeof(can_filter) * config_.filters.size());
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(), size) < 0) {
      const int err = errno;
      return fail(Status::kError, "setsockopt(CAN_RAW_FILTER)", err);
    }
  }
  const can_err_mask_t err_mask = config_.error_frames ? CAN_ERR_MASK : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    const int err = errno;
    return fail(Status::kError, "setsockopt(CAN_RAW_ERR_FILTER)", err);
  }
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) {
    const int err = errno;
    return fail(Status::kError, "setsockopt(SO_TIMESTAMPNS)", err);
  }
  // Frames the kernel dropped because the receive queue was full come with every frame as a
  // running count (best effort: only the statistic depends on it).
  (void)::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
  if (config_.receive_buffer_bytes > 0 &&
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &config_.receive_buffer_bytes,
                   sizeof config_.receive_buffer_bytes) < 0) {
    const int err = errno;
    return fail(Status::kError, "setsockopt(SO_RCVBUF)", err);
  }
  rx_overflow_base_ = stats_.rx_dropped;
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    const int err = errno;
    return fail(isDisconnect(err) ? Status::kDisconnected : Status::kError, "bind", err);
  }
  // A socket bound to a down interface works once it is up, but nothing tells it so: treat
  // "down" as disconnected and let the reopen path pick it up.
  if (!interfaceUp(fd)) {
    return fail(Status::kDisconnected, "interface is down", 0);
  }
  // Install: the first socket becomes fd_; a reopened one replaces the socket behind the
  // same descriptor number (dup2 is atomic), so the transmitting side, which only ever uses
  // fd_, needs no synchronisation: a send in flight uses the old socket or the new one.
  if (fd_ < 0) {
    fd_ = fd;
    guard.fd = -1;
  } else if (::dup2(fd, fd_) < 0) {
    return fail(Status::kError, "dup2", errno);
  }
  socket_generation_.fetch_add(1, std::memory_order_release);
  connected_ = true;
  return Status::kOk;
}

bool SocketCanBus::interfaceUp(int fd) const {
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, config_.interface.c_str(),
              std::min(config_.interface.size(), std::size_t{IFNAMSIZ - 1}));
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl(2) is a variadic C API.
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) {
    return false;
  }
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-union-access): kernel ABI union, no variant.
  return (ifr.ifr_flags & IFF_UP) != 0;
}

Status SocketCanBus::configure() {
  if (lifecycle_ == Lifecycle::kActive) {
    return fail(Status::kError, "configure while active", 0);
  }
  closeSocket();
  adopted_ = false;
  pending_count_ = 0;
  write_saw_disconnect_.store(false, std::memory_order_relaxed);
  const Status s = openSocket();
  if (s != Status::kOk) {
    lifecycle_ = Lifecycle::kUnconfigured;
    return s;
  }
  lifecycle_ = Lifecycle::kInactive;
  return Status::kOk;
}

Status SocketCanBus::configureWithSocket(int fd) {
  if (lifecycle_ == Lifecycle::kActive) {
    ::close(fd);
    return fail(Status::kError, "configure while active", 0);
  }
  closeSocket();
  fd_ = fd;
  adopted_ = true;
  pending_count_ = 0;
  write_saw_disconnect_.store(false, std::memory_order_relaxed);
  socket_generation_.fetch_add(1, std::memory_order_release);
  const int on = 1;
  (void)::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);  // best effort
  connected_ = true;
  lifecycle_ = Lifecycle::kInactive;
  return Status::kOk;
}

Status SocketCanBus::activate() {
  if (lifecycle_ != Lifecycle::kInactive) {
    return fail(Status::kError, "activate before configure", 0);
  }
  lifecycle_ = Lifecycle::kActive;
  return Status::kOk;
}

Status SocketCanBus::deactivate() {
  if (lifecycle_ != Lifecycle::kActive) {
    return fail(Status::kError, "deactivate while inactive", 0);
  }
  stats_.tx_dropped += pending_count_;
  pending_count_ = 0;
  lifecycle_ = Lifecycle::kInactive;
  return Status::kOk;
}

void SocketCanBus::cleanup() {
  closeSocket();
  pending_count_ = 0;
  lifecycle_ = Lifecycle::kUnconfigured;
}

Status SocketCanBus::ensureConnected() {
  if (connected_) {
    return Status::kOk;
  }
  if (adopted_) {
    return fail(Status::kDisconnected, "adopted socket disconnected", 0);
  }
  const std::int64_t now = common::monotonicNowNs();
  if (now < next_reopen_ns_) {
    return Status::kDisconnected;
  }
  next_reopen_ns_ = now + static_cast<std::int64_t>(config_.reopen_interval_ms) * 1'000'000;
  if (openSocket() != Status::kOk) {
    return Status::kDisconnected;
  }
  ++stats_.reopens;
  return Status::kOk;
}

Status SocketCanBus::read(CanFrame& frame, int timeout_ms) {
  if (lifecycle_ != Lifecycle::kActive) {
    return fail(Status::kError, "read while not active", 0);
  }
  if (write_saw_disconnect_.exchange(false, std::memory_order_relaxed) && connected_) {
    (void)disconnected("send failed: interface down or gone", 0);
  }
  if (ensureConnected() != Status::kOk) {
    // Disconnected: wait out the timeout as a read would (a caller's loop must not spin),
    // looking for the interface every reopen interval, and go on reading once it is back.
    const std::int64_t deadline =
        common::monotonicNowNs() + static_cast<std::int64_t>(std::max(timeout_ms, 0)) * 1'000'000;
    for (;;) {
      const std::int64_t now = common::monotonicNowNs();
      if (now >= deadline) {
        return Status::kDisconnected;
      }
      const std::int64_t wake = std::min(deadline, std::max(next_reopen_ns_, now));
      const timespec ts{static_cast<time_t>(wake / 1'000'000'000),
                        static_cast<long>(wake % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      if (ensureConnected() == Status::kOk) {
        break;
      }
    }
    timeout_ms = static_cast<int>(
        std::max<std::int64_t>(0, (deadline - common::monotonicNowNs()) / 1'000'000));
  }
  pollfd pfd{fd_, POLLIN, 0};
  const int ready = ::poll(&pfd, 1, std::max(timeout_ms, 0));
  if (ready < 0) {
    if (errno == EINTR) {
      return Status::kTimeout;
    }
    return fail(Status::kError, "poll", errno);
  }
  if (ready == 0) {
    return Status::kTimeout;
  }

  can_frame cf{};
  iovec iov{&cf, sizeof cf};
  alignas(
      cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    const int err = errno;
    if (err == EAGAIN || err == EWOULDBLOCK || err == EINTR) {
      return Status::kTimeout;
    }
    if (isDisconnect(err)) {
      return disconnected("receive", err);
    }
    return fail(Status::kError, "receive", err);
  }
  if (n == 0 && adopted_) {
    return disconnected("peer closed the socket", 0);
  }
  if (static_cast<std::size_t>(n) != sizeof cf || (msg.msg_flags & MSG_TRUNC) != 0) {
    return fail(Status::kError, "receive: not a classic CAN frame", 0);
  }

  std::int64_t stamp_ns = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      stamp_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t dropped = 0;
      std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
      stats_.rx_dropped = rx_overflow_base_ + dropped;
    }
  }
  const std::int64_t mono = common::monotonicNowNs();
  if (stamp_ns != 0) {
    stamp_ns = std::min(mono, stamp_ns + monotonicMinusRealtimeNs());
  } else {
    stamp_ns = mono;
  }
  // Never before the previous frame: a realtime clock step must not reorder frames.
  stamp_ns = std::max(stamp_ns, last_stamp_ns_);
  last_stamp_ns_ = stamp_ns;

  frame = CanFrame{};
  frame.timestamp_ns = stamp_ns;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-union-access): kernel ABI union, no variant.
  frame.dlc = std::min<std::uint8_t>(cf.len, 8);
  std::copy(cf.data, cf.data + frame.dlc, frame.data.begin());
  if ((cf.can_id & CAN_ERR_FLAG) != 0) {
    frame.error = true;
    frame.id = cf.can_id & CAN_ERR_MASK;
    ++stats_.rx_error_frames;
    if ((frame.id & CAN_ERR_BUSOFF) != 0) {
      ++stats_.bus_off;
    }
    if ((frame.id & CAN_ERR_CRTL) != 0) {
      ++stats_.controller_problems;
    }
  } else {
    frame.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
    frame.id = cf.can_id & (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    ++stats_.rx_frames;
  }
  return Status::kOk;
}

Status SocketCanBus::sendNow(const CanFrame& frame) {
  can_frame cf{};
  cf.can_id = frame.extended ? (frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG : frame.id & CAN_SFF_MASK;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-union-access): kernel ABI union, no variant.
  cf.len = frame.dlc;
  std::copy(frame.data.begin(), frame.data.begin() + frame.dlc, cf.data);
  if (::send(fd_, &cf, sizeof cf, MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<ssize_t>(sizeof cf)) {
    ++stats_.tx_frames;
    return Status::kOk;
  }
  const int err = errno;
  if (err == ENOBUFS || err == EAGAIN || err == EWOULDBLOCK) {
    return Status::kTimeout;
  }
  if (isDisconnect(err)) {
    return writeDisconnected("send", err);
  }
  return failWrite(Status::kError, "send", err);
}

Status SocketCanBus::flushPending() {
  std::size_t sent = 0;
  Status s = Status::kOk;
  while (sent < pending_count_) {
    s = sendNow(pending_[sent]);
    if (s != Status::kOk) {
      break;
    }
    ++sent;
  }
  if (s == Status::kDisconnected) {
    return s;  // pending already dropped
  }
  if (sent > 0) {
    std::move(pending_.begin() + static_cast<std::ptrdiff_t>(sent),
              pending_.begin() + static_cast<std::ptrdiff_t>(pending_count_), pending_.begin());
    pending_count_ -= sent;
  }
  return s == Status::kError ? s : Status::kOk;
}

bool SocketCanBus::keep(const CanFrame& frame) {
  for (std::size_t i = 0; i < pending_count_; ++i) {
    if (pending_[i].id == frame.id && pending_[i].extended == frame.extended) {
      pending_[i] = frame;
      ++stats_.tx_replaced;
      return true;
    }
  }
  if (pending_count_ == kPendingSlots) {
    return false;
  }
  pending_[pending_count_++] = frame;
  ++stats_.tx_deferred;
  return true;
}

Status SocketCanBus::write(const CanFrame& frame) {
  if (lifecycle_ != Lifecycle::kActive) {
    return failWrite(Status::kError, "write while not active", 0);
  }
  if (frame.error || frame.dlc > 8 || frame.id > (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK)) {
    return failWrite(Status::kError, "write: invalid frame (error flag, DLC > 8 or id too large)",
                     0);
  }
  // A socket reopened since the frames were kept back: they are from before an outage.
  const std::uint32_t generation = socket_generation_.load(std::memory_order_acquire);
  if (generation != write_generation_) {
    write_generation_ = generation;
    dropPending();
  }
  if (pending_count_ > 0) {
    const Status s = flushPending();
    if (s == Status::kDisconnected) {
      return s;
    }
  }
  if (pending_count_ > 0) {
    // Still backed up: keep this one too (or replace the older frame of the same id).
    if (keep(frame)) {
      return Status::kOk;
    }
    ++stats_.tx_dropped;
    return failWrite(Status::kError, "transmit queue full, frame dropped", 0);
  }
  const Status s = sendNow(frame);
  if (s != Status::kTimeout) {
    return s;
  }
  if (keep(frame)) {
    return Status::kOk;
  }
  ++stats_.tx_dropped;
  return failWrite(Status::kError, "transmit queue full, frame dropped", 0);
}

}  // namespace divsnav::hw
