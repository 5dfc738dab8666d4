#pragma once

#include <cstdint>
#include <string>
#include <vector>

struct v4l2_pix_format;

namespace divsnav::test {

/// \brief Test helper (guest only): vivid's video output node, the "cable" end of its HDMI
/// output → HDMI input loopback. open() finds the node and sets its output, DV timings
/// (640x480p60) and format, and maps three output buffers; show() puts one image on the cable.
/// Only the output node's own settings, so it may be opened while another process (divsd)
/// streams from the capture node. Exceptions-free bool returns with error(); not real-time code.
class VividOutput {
 public:
  VividOutput() = default;
  ~VividOutput() { close(); }
  VividOutput(const VividOutput&) = delete;
  VividOutput& operator=(const VividOutput&) = delete;

  /// \brief Finds and sets up the output node for \a fourcc (GREY or YUYV) at 640x480.
  [[nodiscard]] bool open(std::uint32_t fourcc);
  /// \brief Shows \a image (packed rows of image.size() / 480 bytes: 640 for GREY, 1280 for
  /// YUYV) until the next show(), waiting up to about 2 s for a buffer vivid has finished with.
  [[nodiscard]] bool show(const std::vector<std::uint8_t>& image);
  /// \brief Sets the output node's control named \a name (e.g. "Disconnect": every vivid node
  /// then answers ENODEV until its last user has closed it).
  [[nodiscard]] bool setControl(const char* name, int value);
  /// \brief Unmaps and closes the node.
  void close();

  [[nodiscard]] const std::string& error() const { return error_; }

  static constexpr int kWidth = 640;
  static constexpr int kHeight = 480;

 private:
  bool fail(const std::string& what);

  int fd_ = -1;
  std::string error_;
  std::uint32_t bytes_per_line_ = 0;
  std::uint32_t size_image_ = 0;
  std::vector<std::uint8_t*> maps_;
  std::vector<std::size_t> lengths_;
  std::vector<bool> free_;
  bool streaming_ = false;
};

/// \brief Sets the control named \a name on the V4L2 node \a fd. \return false with \a error set
/// (the ioctl's errno; ENOENT when no control has that name).
[[nodiscard]] bool setV4l2Control(int fd, const char* name, int value, std::string& error);

/// \brief Opens the first of vivid's nodes for \a buffer_type (V4L2_BUF_TYPE_VIDEO_CAPTURE or
/// _OUTPUT) and sets its input or output 0, the DV timings 640x480p60 and the format \a fourcc at
/// 640x480. \return the node's fd (the caller closes it), its path in \a path and its format in
/// \a format (either may be null); −1 with \a error set when there is none or it refuses.
int openVividNode(std::uint32_t buffer_type, std::uint32_t fourcc, std::string* path,
                  v4l2_pix_format* format, std::string& error);

/// \brief ioctl(2), retried on EINTR.
int xioctl(int fd, unsigned long request, void* arg);

}  // namespace divsnav::test
