#include "divsnav/hardware/status_led.h"

#include <fcntl.h>
#include <linux/gpio.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <gpiod.hpp>
#include <system_error>
#include <utility>

#include "gpio_line_lookup.h"

namespace divsnav::hw {
namespace {

[[nodiscard]] bool isGone(int err) {
  return err == ENODEV || err == ENXIO;
}

}  // namespace

StatusLed::StatusLed(StatusLedConfig config) : config_(std::move(config)) {}

StatusLed::~StatusLed() {
  cleanup();
}

Status StatusLed::fail(Status status, const std::string& what) {
  error_ = config_.chip.empty() ? "status LED line '" + config_.line_name + "': " + what
                                : "status LED line " + std::to_string(config_.line_offset) +
                                      " of " + config_.chip + ": " + what;
  return status;
}

Status StatusLed::configure() {
  if (lifecycle_ != Lifecycle::kUnconfigured) {
    return fail(Status::kError, "configure() called twice (cleanup() first)");
  }
  try {
    auto found = findGpioLine(config_.line_name, config_.chip, config_.line_offset);
    if (auto* why = std::get_if<std::string>(&found)) {
      return fail(Status::kError, *why);
    }
    gpiod::line line = std::get<gpiod::line>(std::move(found));
    chip_name_ = line.get_chip().name();
    offset_ = line.offset();
  } catch (const std::system_error& e) {
    return fail(isGone(e.code().value()) ? Status::kDisconnected : Status::kError, e.what());
  } catch (const std::exception& e) {
    return fail(Status::kError, e.what());
  }
  // The chip's own descriptor, for the request: it pins the chip found here (a chip that
  // goes away makes the request fail with ENODEV rather than find another one).
  const std::string path = "/dev/" + chip_name_;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic for its mode.
  chip_.reset(::open(path.c_str(), O_RDWR | O_CLOEXEC));
  if (!chip_.valid()) {
    const int e = errno;
    return fail(isGone(e) || e == ENOENT ? Status::kDisconnected : Status::kError,
                "opening " + path + ": " + std::strerror(e));
  }
  lifecycle_ = Lifecycle::kInactive;
  return Status::kOk;
}

Status StatusLed::activate() {
  if (lifecycle_ == Lifecycle::kActive) {
    return Status::kOk;
  }
  if (lifecycle_ != Lifecycle::kInactive) {
    return fail(Status::kError, "activate() before configure()");
  }
  gpiohandle_request req{};
  req.lineoffsets[0] = offset_;
  req.flags = GPIOHANDLE_REQUEST_OUTPUT;
  req.default_values[0] = config_.active_low ? 1 : 0;  // off
  req.lines = 1;
  const std::size_t n = std::min(config_.consumer.size(), sizeof req.consumer_label - 1);
  std::memcpy(req.consumer_label, config_.consumer.data(), n);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl(2) is a variadic C API.
  if (::ioctl(chip_.get(), GPIO_GET_LINEHANDLE_IOCTL, &req) < 0) {
    const int e = errno;
    std::string what = "requesting it as an output on " + chip_name_ + ": " + std::strerror(e);
    if (e == EBUSY) {
      gpioline_info info{};
      info.line_offset = offset_;
      // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl(2) is a variadic C API.
      if (::ioctl(chip_.get(), GPIO_GET_LINEINFO_IOCTL, &info) == 0 && info.consumer[0] != '\0') {
        what += " (held by '" +
                std::string(info.consumer, ::strnlen(info.consumer, sizeof info.consumer)) + "')";
      }
    }
    return fail(isGone(e) ? Status::kDisconnected : Status::kError, what);
  }
  handle_.reset(req.fd);
  lit_ = false;
  lifecycle_ = Lifecycle::kActive;
  return Status::kOk;
}

int StatusLed::drive(bool on) {
  gpiohandle_data data{};
  data.values[0] = on != config_.active_low ? 1 : 0;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl(2) is a variadic C API.
  return ::ioctl(handle_.get(), GPIOHANDLE_SET_LINE_VALUES_IOCTL, &data) < 0 ? -errno : 0;
}

Status StatusLed::write(bool on) {
  if (lifecycle_ != Lifecycle::kActive) {
    return fail(Status::kError, "write() while not active");
  }
  if (const int r = drive(on); r < 0) {
    return fail(isGone(-r) ? Status::kDisconnected : Status::kError,
                std::string("setting its level: ") + std::strerror(-r));
  }
  lit_ = on;
  return Status::kOk;
}

Status StatusLed::deactivate() {
  if (lifecycle_ != Lifecycle::kActive) {
    return Status::kOk;
  }
  const int r = drive(false);
  handle_.reset();  // releases the line
  lit_ = false;
  lifecycle_ = Lifecycle::kInactive;
  if (r < 0) {
    return fail(isGone(-r) ? Status::kDisconnected : Status::kError,
                std::string("driving it off: ") + std::strerror(-r));
  }
  return Status::kOk;
}

void StatusLed::cleanup() {
  if (lifecycle_ == Lifecycle::kActive) {
    (void)deactivate();
  }
  chip_.reset();
  chip_name_.clear();
  offset_ = 0;
  lifecycle_ = Lifecycle::kUnconfigured;
}

}  // namespace divsnav::hw
