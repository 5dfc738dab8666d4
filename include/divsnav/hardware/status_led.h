#pragma once

#include <string>

#include "divsnav/hardware/status.h"
#include "divsnav/hardware/unique_fd.h"

namespace divsnav::hw {

/// \brief Settings of the status LED's GPIO output line (parsed by the caller; no I/O here).
/// Same shape as GpioButtonConfig.
struct StatusLedConfig {
  std::string line_name = "status_led";  ///< GPIO line name, searched on every chip
  /// When not empty: the line is offset \a line_offset on this chip (a name such as
  /// "gpiochip0" or a /dev/gpiochipN path) and line_name is not searched.
  std::string chip{};
  unsigned line_offset = 0;
  bool active_low = false;         ///< the LED lights when the line is driven to 0
  std::string consumer = "divsd";  ///< shown by gpioinfo while the line is held
};

/// \brief The status LED on a GPIO output line (GPIO character device).
///
/// State machine (Lifecycle, see status.h): configure() finds the line, by name on every chip
/// or by chip + offset, through libgpiod 1.6's C++ bindings (kError when there is none);
/// activate() requests it as an output, driven off; write() drives it; deactivate() drives it
/// off and releases it (another process may then take it); cleanup() forgets it.
///
/// The request is the GPIO uAPI v1 line handle (GPIO_GET_LINEHANDLE_IOCTL, the one libgpiod
/// 1.6 makes) on a descriptor this class owns, so that write() is exactly one
/// GPIOHANDLE_SET_LINE_VALUES_IOCTL: libgpiod 1.6's C++ line::set_value() builds two
/// std::vectors on every call. The physical level is requested and the polarity applied
/// here (active_low: lit is 0).
///
/// Errors: libgpiod's exceptions never leave this class. Every failure returns kError with a
/// sentence in lastError(), or kDisconnected when the chip went away (ENODEV): cleanup() and
/// configure() again once it is back.
///
/// Real-time safety: write() does not allocate, lock or log (one ioctl); on failure it sets
/// lastError(), which allocates. configure(), activate(), deactivate() and cleanup() are not
/// real-time safe. One thread uses an object.
class StatusLed {
 public:
  explicit StatusLed(StatusLedConfig config);
  ~StatusLed();
  StatusLed(const StatusLed&) = delete;
  StatusLed& operator=(const StatusLed&) = delete;
  StatusLed(StatusLed&&) = delete;
  StatusLed& operator=(StatusLed&&) = delete;

  /// \brief Finds the line (unconfigured → inactive). Not real-time safe.
  [[nodiscard]] Status configure();
  /// \brief Requests the line as an output, initially off (inactive → active; kOk when already
  /// active). kError when another consumer holds the line. Not real-time safe.
  [[nodiscard]] Status activate();
  /// \brief Lights the LED (\a on true) or darkens it. Only while active. Real-time safe.
  [[nodiscard]] Status write(bool on);
  /// \brief Drives the LED off and releases the line (active → inactive; kOk when not active).
  /// The line is released even when driving it off fails. Not real-time safe.
  [[nodiscard]] Status deactivate();
  /// \brief Releases everything (any state → unconfigured). Not real-time safe.
  void cleanup();

  /// \brief The latest failure, a sentence naming the line.
  [[nodiscard]] const std::string& lastError() const { return error_; }
  /// \brief The chip holding the line, e.g. "gpiochip0" (valid after configure()).
  [[nodiscard]] const std::string& chipName() const { return chip_name_; }
  /// \brief The line's offset on its chip (valid after configure()).
  [[nodiscard]] unsigned int lineOffset() const { return offset_; }
  /// \brief The level last written (false after activate() and deactivate()).
  [[nodiscard]] bool lit() const { return lit_; }
  [[nodiscard]] Lifecycle lifecycle() const { return lifecycle_; }

 private:
  Status fail(Status status, const std::string& what);
  /// One GPIOHANDLE_SET_LINE_VALUES_IOCTL: 0 or -errno.
  [[nodiscard]] int drive(bool on);

  StatusLedConfig config_;
  Lifecycle lifecycle_ = Lifecycle::kUnconfigured;
  std::string chip_name_;
  unsigned int offset_ = 0;
  UniqueFd chip_;    ///< the chip, from configure()
  UniqueFd handle_;  ///< the line handle while active
  bool lit_ = false;
  std::string error_;
};

}  // namespace divsnav::hw
