#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vivid_output.h"

namespace divsnav::test {

/// \brief Test helper (guest only): drives vivid's HDMI output → HDMI input loopback, so frames a
/// test writes into the output node arrive on the capture node. open() finds vivid's capture
/// node, sets its input, DV timings (640x480p60) and format, opens the output node with the same
/// (VividOutput), turns on loop_video and turns off the OSD text; show() puts one image on the
/// "cable".
/// Uses exceptions-free bool returns with error(); not real-time code.
class VividLoopback {
 public:
  VividLoopback() = default;
  ~VividLoopback() { close(); }
  VividLoopback(const VividLoopback&) = delete;
  VividLoopback& operator=(const VividLoopback&) = delete;

  /// \brief Sets the loopback up for \a fourcc (GREY or YUYV) at 640x480.
  [[nodiscard]] bool open(std::uint32_t fourcc);
  /// \brief Shows \a image (packed rows: 640 or 1280 bytes each) until the next show().
  [[nodiscard]] bool show(const std::vector<std::uint8_t>& image);
  /// \brief Sets the capture node's control named \a name (e.g. "Disconnect").
  [[nodiscard]] bool setControl(const char* name, int value);
  /// \brief Unmaps and closes everything (the module can then be unloaded).
  void close();

  [[nodiscard]] const std::string& capturePath() const { return capture_path_; }
  [[nodiscard]] const std::string& error() const { return error_; }

  static constexpr int kWidth = VividOutput::kWidth;
  static constexpr int kHeight = VividOutput::kHeight;

 private:
  int capture_fd_ = -1;
  std::string capture_path_;
  std::string error_;
  VividOutput output_;
};

/// \brief Reloads the vivid module with the harness's options ($DIVSNAV_VIVID_OPTS): the way a
/// test unplugs the camera for good and plugs it back. \return false with a message on failure.
[[nodiscard]] bool reloadVivid(std::string& error);

}  // namespace divsnav::test
