#pragma once
// Finding the GPIO line of a device (the teach button, the status LED): by name on every chip,
// or by chip and offset. Internal to the GPIO backends (both link libgpiod's C++ bindings).

#include <gpiod.hpp>
#include <string>
#include <variant>

namespace divsnav::hw {

/// \brief The line \a line_name (searched on every chip) when \a chip is empty, else line
/// \a offset of \a chip (a name such as "gpiochip0" or a /dev path).
/// \return the line, or why there is none (a sentence). Throws what libgpiod throws (the
/// callers turn std::system_error into kError / kDisconnected).
inline std::variant<gpiod::line, std::string> findGpioLine(const std::string& line_name,
                                                           const std::string& chip,
                                                           unsigned offset) {
  if (chip.empty()) {
    if (line_name.empty()) {
      return std::string("neither a line name nor a chip is given");
    }
    gpiod::line line = gpiod::find_line(line_name);
    if (!line) {
      return std::string("no GPIO chip has a line of that name");
    }
    return line;
  }
  gpiod::chip c(chip, gpiod::chip::OPEN_LOOKUP);
  if (offset >= c.num_lines()) {
    return "the chip has only " + std::to_string(c.num_lines()) + " lines";
  }
  return c.get_line(offset);
}

}  // namespace divsnav::hw
