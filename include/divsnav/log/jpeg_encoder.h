#pragma once
// A mono8 JPEG compressor over libturbojpeg: the flight log's thumbnails, the review report's
// inline images.

#include <cstdint>
#include <string>

namespace divsnav::log {

/// \brief A reusable libturbojpeg compressor for mono8 images (its handle made on first use,
/// destroyed with it). One thread.
class JpegEncoder {
 public:
  JpegEncoder() = default;
  ~JpegEncoder();
  JpegEncoder(const JpegEncoder&) = delete;
  JpegEncoder& operator=(const JpegEncoder&) = delete;
  JpegEncoder(JpegEncoder&&) = delete;
  JpegEncoder& operator=(JpegEncoder&&) = delete;
  /// \brief Compresses \a pixels (width × height, packed mono8) at \a quality (1 … 100) and
  /// returns the JPEG file as base64. \return false when libturbojpeg failed.
  [[nodiscard]] bool encode(const std::uint8_t* pixels, int width, int height, int quality,
                            std::string& base64_out);

 private:
  void* handle_ = nullptr;  // tjhandle
};

}  // namespace divsnav::log
