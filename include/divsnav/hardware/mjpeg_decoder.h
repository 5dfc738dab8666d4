#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace divsnav::hw {

/// \brief Decodes MJPEG camera frames straight to 8-bit gray with libturbojpeg, optionally at
/// 1/2, 1/4 or 1/8 scale (the IDCT does the downscale: far cheaper than decode + resize).
///
/// State: created empty (no libturbojpeg handle, no I/O); init() makes the handle; decode() may
/// then be called any number of times; the destructor frees the handle. Not copyable.
/// decode() does not allocate in this class, but libjpeg allocates its per-image work memory
/// inside each call: MJPEG is the one camera path that is not allocation-free.
/// Thread safety: one decoder per thread.
class MjpegDecoder {
 public:
  MjpegDecoder() = default;
  ~MjpegDecoder();
  MjpegDecoder(const MjpegDecoder&) = delete;
  MjpegDecoder& operator=(const MjpegDecoder&) = delete;
  MjpegDecoder(MjpegDecoder&&) = delete;
  MjpegDecoder& operator=(MjpegDecoder&&) = delete;

  /// \brief Creates the libturbojpeg decompressor. \return false on failure (lastError()).
  [[nodiscard]] bool init();

  /// \brief Reads the size of the JPEG image in \a data without decoding it.
  [[nodiscard]] bool readSize(const std::uint8_t* data, std::size_t size_bytes, int& width,
                              int& height);

  /// \brief Decodes one JPEG image to gray at 1 / \a scale_denominator of its size.
  /// \param[in]  data, size_bytes   the compressed frame
  /// \param[in]  scale_denominator  1, 2, 4 or 8
  /// \param[out] dst                gray output, rows \a dst_stride_bytes apart
  /// \param[in]  dst_width, dst_height  the size \a dst holds; the scaled image must match it
  /// \return false when the data is not a JPEG image of the expected size (lastError()).
  [[nodiscard]] bool decode(const std::uint8_t* data, std::size_t size_bytes, int scale_denominator,
                            std::uint8_t* dst, std::ptrdiff_t dst_stride_bytes, int dst_width,
                            int dst_height);

  /// \brief Why the last call failed.
  [[nodiscard]] const std::string& lastError() const { return error_; }

 private:
  void* handle_ = nullptr;  ///< tjhandle
  std::string error_;
};

}  // namespace divsnav::hw
