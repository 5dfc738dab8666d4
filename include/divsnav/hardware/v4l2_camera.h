#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "divsnav/hardware/camera.h"
#include "divsnav/hardware/mjpeg_decoder.h"
#include "divsnav/hardware/pixel_format.h"
#include "divsnav/hardware/unique_fd.h"

namespace divsnav::hw {

/// \brief Settings of the V4L2 camera backend (parsed by the caller, no I/O here).
struct V4l2CameraConfig {
  /// Device: a path (`/dev/video0`, `/dev/v4l/by-id/usb-…-video-index0`; symlinks are resolved
  /// at every open, so a replugged camera is found again) or a bare index ("0" = /dev/video0).
  std::string device = "0";
  int width = 640;   ///< wanted output width, pixels
  int height = 480;  ///< wanted output height, pixels
  int fps = 30;      ///< wanted frame rate, frames/s (0: leave the driver's)
  /// Formats in order of preference; the first the device offers is used.
  std::vector<PixelFormat> formats = {PixelFormat::kGrey, PixelFormat::kYuyv, PixelFormat::kMjpeg};
  int buffer_count = 4;  ///< mmap buffers to request, 2 … kMaxBuffers
};

/// \brief Event counters of a V4l2Camera (monotonic over the object's life).
struct V4l2CameraStats {
  std::uint64_t frames = 0;         ///< frames returned by read()
  std::uint64_t dropped = 0;        ///< frames lost, from gaps in the driver's sequence
  std::uint64_t timeouts = 0;       ///< read() calls that returned kTimeout (stalls)
  std::uint64_t disconnects = 0;    ///< times the device went away (ENODEV)
  std::uint64_t reopens = 0;        ///< times it came back and streaming resumed
  std::uint64_t decode_errors = 0;  ///< MJPEG frames that could not be decoded (skipped)
};

/// \brief A V4L2 webcam as a divsnav::hw::Camera: mmap streaming, GREY / YUYV / MJPEG turned
/// into 8-bit gray, monotonic timestamps, poll with timeout, unplug detection and reopen.
///
/// State machine (Lifecycle, see status.h):
///   unconfigured →configure()→ inactive →activate()→ active →deactivate()→ inactive
///   →cleanup()→ unconfigured.
/// configure() opens the device, negotiates format, size and frame interval, and maps the
/// buffers; activate() queues them and starts streaming. While active, read() returns
/// kDisconnected once when the device goes away (ENODEV: the fd and buffers are released at
/// once so the driver can go) and keeps returning it, after waiting its timeout, until the
/// device node is back; then read() reopens it with the same settings (this one call
/// allocates and may take a few ms) and frames flow again. kTimeout means no frame within the
/// timeout: a stall when it persists. CameraFrame::sequence is strictly increasing over the
/// object's life (across reopens too); a jump of n means n - 1 frames were lost.
///
/// Real-time safety: read() neither allocates, locks nor logs in steady state (GREY: the frame
/// views the driver's buffer; YUYV: copied into a buffer sized at configure(); MJPEG: see
/// MjpegDecoder). Errors set lastError(), which allocates — off the steady-state path.
/// Thread safety: one thread uses an object; it may move between threads between calls.
class V4l2Camera final : public Camera {
 public:
  static constexpr int kMaxBuffers = 8;

  /// \brief Keeps \a config; no I/O.
  explicit V4l2Camera(V4l2CameraConfig config);
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;
  V4l2Camera(V4l2Camera&&) = delete;
  V4l2Camera& operator=(V4l2Camera&&) = delete;

  /// \brief Opens the device, negotiates format, size and frame interval, maps the buffers.
  /// kDisconnected when the node is missing or went away, kError otherwise (lastError() says
  /// why); nothing stays open on failure. Not real-time safe (allocates, may take ms).
  [[nodiscard]] Status configure() override;
  /// \brief Queues the buffers and starts streaming (reopening a device that went away while
  /// inactive). Not real-time safe.
  [[nodiscard]] Status activate() override;
  /// \brief Waits up to \a timeout_ms for the next frame; the frame stays valid until the next
  /// read(), deactivate() or cleanup(). Real-time safe (see class comment).
  [[nodiscard]] Status read(CameraFrame& frame, int timeout_ms) override;
  /// \brief read() with the conversion (YUYV, MJPEG) written straight into \a out, or a GREY
  /// frame copied into it and its buffer queued back to the driver at once (see Camera).
  [[nodiscard]] Status readInto(CameraFrame& frame, int timeout_ms,
                                std::span<std::uint8_t> out) override;
  /// \brief Stops streaming; the buffers stay mapped. Not real-time safe (an ioctl).
  [[nodiscard]] Status deactivate() override;
  /// \brief Deactivates if needed, unmaps, closes. Not real-time safe.
  void cleanup() override;
  [[nodiscard]] int width() const override { return out_width_; }
  [[nodiscard]] int height() const override { return out_height_; }
  [[nodiscard]] const std::string& lastError() const override { return error_; }

  /// \brief The format in use (valid after configure()).
  [[nodiscard]] PixelFormat pixelFormat() const { return format_; }
  /// \brief The driver's frame interval, nanoseconds (0 when it does not say).
  [[nodiscard]] std::int64_t frameIntervalNs() const { return frame_interval_ns_; }
  /// \brief The device node actually opened (symlinks and indices resolved).
  [[nodiscard]] const std::string& devicePath() const { return device_path_; }
  [[nodiscard]] const V4l2CameraStats& stats() const { return stats_; }
  [[nodiscard]] Lifecycle lifecycle() const { return lifecycle_; }

 private:
  struct Buffer {
    std::uint8_t* data = nullptr;
    std::size_t length = 0;
  };

  // open() runs the steps below in order (up to startStreaming(), which activate() runs); on
  // any failure it release()s what they got.
  [[nodiscard]] Status open();  ///< open + negotiate + map (configure's work)
  /// Resolves the device path, opens fd_, rejects a device without capture and streaming.
  [[nodiscard]] Status openDevice();
  /// Sets the first of config_.formats that the device offers and accepts (S_FMT).
  [[nodiscard]] Status negotiateFormat();
  /// S_FMT with \a wanted; \a chosen when the driver took it as usable. Not kOk only when
  /// the device went away, is busy, or came back with another format at a reopen.
  [[nodiscard]] Status tryFormat(PixelFormat wanted, bool& chosen);
  void negotiateFrameInterval();      ///< asks for 1/fps, keeps the driver's frame_interval_ns_
  [[nodiscard]] Status mapBuffers();  ///< REQBUFS + QUERYBUF + mmap of every buffer
  [[nodiscard]] Status prepareConversion();  ///< sizes gray_, starts the MJPEG decoder
  [[nodiscard]] Status startStreaming();     ///< QBUF every buffer, STREAMON
  void release();  ///< unmap, free the buffers, close; no ioctl on failure
  [[nodiscard]] Status fail(Status status, const char* what, int error_number);
  [[nodiscard]] Status deviceGone(int error_number);
  [[nodiscard]] Status tryReopen(int timeout_ms);
  [[nodiscard]] int requeueHeld();  ///< QBUF the lent buffer; 0 or errno
  /// read() and readInto(): \a out nullptr, or out_width_ × out_height_ packed bytes.
  [[nodiscard]] Status readFrame(CameraFrame& frame, int timeout_ms, std::uint8_t* out);

  V4l2CameraConfig config_;
  Lifecycle lifecycle_ = Lifecycle::kUnconfigured;
  bool disconnected_ = false;  ///< active, but the device is gone
  UniqueFd fd_;
  std::string device_path_;
  std::string error_;
  PixelFormat format_ = PixelFormat::kGrey;
  int cap_width_ = 0;  ///< negotiated capture size, pixels
  int cap_height_ = 0;
  std::uint32_t bytes_per_line_ = 0;
  int out_width_ = 0;  ///< output (gray) size, pixels
  int out_height_ = 0;
  int scale_denominator_ = 1;
  std::int64_t frame_interval_ns_ = 0;
  std::array<Buffer, kMaxBuffers> buffers_{};
  int buffer_count_ = 0;
  int held_index_ = -1;  ///< buffer dequeued and lent out by the last read(), -1 when none
  std::vector<std::uint8_t> gray_;  ///< converted output for YUYV and MJPEG
  MjpegDecoder decoder_;
  bool have_sequence_ = false;       ///< last_sequence_ is from the current stream
  bool numbered_ = false;            ///< a frame has been numbered (last_number_ valid)
  std::uint32_t last_sequence_ = 0;  ///< the driver's counter on the last frame
  std::uint64_t last_number_ = 0;    ///< CameraFrame::sequence of the last frame
  V4l2CameraStats stats_;
};

}  // namespace divsnav::hw
