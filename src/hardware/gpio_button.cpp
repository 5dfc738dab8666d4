#include "divsnav/hardware/gpio_button.h"

#include <linux/gpio.h>
#include <poll.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <gpiod.hpp>
#include <system_error>
#include <utility>

#include "divsnav/common/clock.h"
#include "gpio_line_lookup.h"

namespace divsnav::hw {
namespace {

[[nodiscard]] bool isGone(const std::system_error& e) {
  return e.code().value() == ENODEV || e.code().value() == ENXIO;
}

}  // namespace

struct GpioButton::Line {
  gpiod::line line;
  int fd = -1;  ///< the line's event fd while requested (owned by line)
};

GpioButton::GpioButton(GpioButtonConfig config)
    : config_(std::move(config)), debouncer_(config_.debounce) {}

GpioButton::~GpioButton() {
  cleanup();
}

Status GpioButton::fail(Status status, const std::string& what) {
  error_ = config_.chip.empty() ? "gpio line '" + config_.line_name + "': " + what
                                : "gpio line " + std::to_string(config_.line_offset) + " of " +
                                      config_.chip + ": " + what;
  return status;
}

Status GpioButton::configure() {
  if (lifecycle_ != Lifecycle::kUnconfigured) {
    return fail(Status::kError, "configure() called twice (cleanup() first)");
  }
  if (config_.debounce.settle_ns < 0 || config_.debounce.long_press_ns <= 0) {
    return fail(Status::kError, "settle time must be >= 0 and long-press duration > 0");
  }
  try {
    auto found = findGpioLine(config_.line_name, config_.chip, config_.line_offset);
    if (auto* why = std::get_if<std::string>(&found)) {
      return fail(Status::kError, *why);
    }
    gpiod::line line = std::get<gpiod::line>(std::move(found));
    chip_name_ = line.get_chip().name();
    offset_ = line.offset();
    line_ = std::make_unique<Line>(Line{std::move(line)});
  } catch (const std::system_error& e) {
    return fail(isGone(e) ? Status::kDisconnected : Status::kError, e.what());
  } catch (const std::exception& e) {
    return fail(Status::kError, e.what());
  }
  lifecycle_ = Lifecycle::kInactive;
  return Status::kOk;
}

Status GpioButton::activate() {
  if (lifecycle_ == Lifecycle::kActive) {
    return Status::kOk;
  }
  if (lifecycle_ != Lifecycle::kInactive) {
    return fail(Status::kError, "activate() before configure()");
  }
  try {
    // Physical levels are requested (no FLAG_ACTIVE_LOW): the polarity is applied here, the
    // same way for the sampled level and for the edges.
    line_->line.request({config_.consumer, gpiod::line_request::EVENT_BOTH_EDGES, 0});
    line_->fd = line_->line.event_get_fd();
    const bool high = line_->line.get_value() != 0;
    debouncer_ = Debouncer(config_.debounce);
    debouncer_.reset(high != config_.active_low, common::monotonicNowNs());
  } catch (const std::system_error& e) {
    return fail(isGone(e) ? Status::kDisconnected : Status::kError, e.what());
  } catch (const std::exception& e) {
    return fail(Status::kError, e.what());
  }
  raw_edges_ = 0;
  resyncs_ = 0;
  lifecycle_ = Lifecycle::kActive;
  return Status::kOk;
}

int GpioButton::edgePending(int timeout_ms) {
  // poll(2) on the line's event fd, not gpiod::line::event_wait(): that one builds a
  // line_bulk (a std::vector) on every call. A hung-up fd counts as pending: event_read()
  // then throws ENODEV, which read() reports as kDisconnected.
  pollfd p{line_->fd, POLLIN | POLLPRI, 0};
  int r = -1;
  do {
    r = ::poll(&p, 1, timeout_ms);
  } while (r < 0 && errno == EINTR);
  return r < 0 ? -errno : (r > 0 ? 1 : 0);
}

Status GpioButton::read(ButtonEvent& event, int timeout_ms) {
  if (lifecycle_ != Lifecycle::kActive) {
    return fail(Status::kError, "read() while not active");
  }
  const std::int64_t deadline_ns =
      common::monotonicNowNs() + static_cast<std::int64_t>(std::max(timeout_ms, 0)) * 1'000'000;
  try {
    for (;;) {
      // The clock first, then the edges already queued: those happened before now_ns, so
      // the debouncer must see them before it may settle a level at now_ns.
      const std::int64_t now_ns = common::monotonicNowNs();
      int pending = 0;
      while ((pending = edgePending(0)) > 0) {
        const gpiod::line_event edge = line_->line.event_read();
        ++raw_edges_;
        const bool high = edge.event_type == gpiod::line_event::RISING_EDGE;
        const auto stamp = static_cast<std::int64_t>(edge.timestamp.count());
        if (auto done = debouncer_.edge(high != config_.active_low, stamp)) {
          event = *done;
          return Status::kOk;
        }
      }
      if (pending < 0) {
        return fail(Status::kError, std::string("poll: ") + std::strerror(-pending));
      }
      // Before a level settles, check it against the line itself: the v1 uAPI can merge two
      // edges that come close together into one event (its threaded handler reads the level
      // to tell rising from falling), which would leave the debouncer on the wrong level.
      if (auto settle = debouncer_.nextDeadline(); settle && *settle <= now_ns) {
        gpiohandle_data data{};  // the event fd answers this ioctl; no allocation, unlike
                                 // gpiod::line::get_value()
        // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl(2) is a variadic C API.
        if (::ioctl(line_->fd, GPIOHANDLE_GET_LINE_VALUES_IOCTL, &data) < 0) {
          const int e = errno;
          return fail(e == ENODEV ? Status::kDisconnected : Status::kError,
                      std::string("reading the level: ") + std::strerror(e));
        }
        const bool level = (data.values[0] != 0) != config_.active_low;
        if (level != debouncer_.rawPressed()) {
          ++resyncs_;
          if (auto done = debouncer_.edge(level, now_ns)) {
            event = *done;
            return Status::kOk;
          }
          continue;
        }
      }
      if (auto done = debouncer_.poll(now_ns)) {
        event = *done;
        return Status::kOk;
      }
      if (now_ns >= deadline_ns) {
        return Status::kTimeout;
      }
      // Sleep until the next edge, the pending level's settle time or the caller's deadline.
      std::int64_t wake_ns = deadline_ns;
      if (auto settle = debouncer_.nextDeadline()) {
        wake_ns = std::min(wake_ns, *settle);
      }
      const std::int64_t wait_ns = std::max<std::int64_t>(wake_ns - now_ns, 0);
      pending = edgePending(static_cast<int>((wait_ns + 999'999) / 1'000'000));
      if (pending < 0) {
        return fail(Status::kError, std::string("poll: ") + std::strerror(-pending));
      }
    }
  } catch (const std::system_error& e) {
    return fail(isGone(e) ? Status::kDisconnected : Status::kError, e.what());
  } catch (const std::exception& e) {
    return fail(Status::kError, e.what());
  }
}

Status GpioButton::deactivate() {
  if (lifecycle_ != Lifecycle::kActive) {
    return Status::kOk;
  }
  lifecycle_ = Lifecycle::kInactive;
  try {
    line_->line.release();
  } catch (const std::exception& e) {
    return fail(Status::kError, e.what());
  }
  return Status::kOk;
}

void GpioButton::cleanup() {
  if (lifecycle_ == Lifecycle::kActive) {
    (void)deactivate();
  }
  line_.reset();
  lifecycle_ = Lifecycle::kUnconfigured;
}

}  // namespace divsnav::hw
