#include "divsnav/hardware/mjpeg_decoder.h"

#include <turbojpeg.h>

#include <climits>

namespace divsnav::hw {

MjpegDecoder::~MjpegDecoder() {
  if (handle_ != nullptr) {
    tjDestroy(handle_);
  }
}

bool MjpegDecoder::init() {
  if (handle_ != nullptr) {
    return true;
  }
  handle_ = tjInitDecompress();
  if (handle_ == nullptr) {
    error_ = std::string("tjInitDecompress: ") + tjGetErrorStr2(nullptr);
    return false;
  }
  return true;
}

bool MjpegDecoder::readSize(const std::uint8_t* data, std::size_t size_bytes, int& width,
                            int& height) {
  if (handle_ == nullptr) {
    error_ = "decoder not initialised";
    return false;
  }
  if (data == nullptr || size_bytes == 0 || size_bytes > ULONG_MAX) {
    error_ = "empty frame";
    return false;
  }
  int subsampling = 0;
  int colorspace = 0;
  if (tjDecompressHeader3(handle_, data, static_cast<unsigned long>(size_bytes), &width, &height,
                          &subsampling, &colorspace) != 0) {
    error_ = std::string("not a JPEG image: ") + tjGetErrorStr2(handle_);
    return false;
  }
  return true;
}

bool MjpegDecoder::decode(const std::uint8_t* data, std::size_t size_bytes, int scale_denominator,
                          std::uint8_t* dst, std::ptrdiff_t dst_stride_bytes, int dst_width,
                          int dst_height) {
  if (scale_denominator != 1 && scale_denominator != 2 && scale_denominator != 4 &&
      scale_denominator != 8) {
    error_ = "scale denominator must be 1, 2, 4 or 8";
    return false;
  }
  int width = 0;
  int height = 0;
  if (!readSize(data, size_bytes, width, height)) {
    return false;
  }
  const tjscalingfactor factor{1, scale_denominator};
  const int scaled_width = TJSCALED(width, factor);
  const int scaled_height = TJSCALED(height, factor);
  if (scaled_width != dst_width || scaled_height != dst_height || dst_stride_bytes < dst_width ||
      dst_stride_bytes > INT_MAX) {
    error_ = "JPEG frame is " + std::to_string(width) + "x" + std::to_string(height) +
             ", expected " + std::to_string(dst_width) + "x" + std::to_string(dst_height) +
             " at 1/" + std::to_string(scale_denominator);
    return false;
  }
  // TJFLAG_FASTDCT: the integer fast IDCT; a navigation camera does not need the last LSB.
  if (tjDecompress2(handle_, data, static_cast<unsigned long>(size_bytes), dst, scaled_width,
                    static_cast<int>(dst_stride_bytes), scaled_height, TJPF_GRAY,
                    TJFLAG_FASTDCT | TJFLAG_NOREALLOC) != 0) {
    // Corrupt data still fills the image as far as it goes; a warning is not a failure.
    if (tjGetErrorCode(handle_) == TJERR_WARNING) {
      return true;
    }
    error_ = std::string("JPEG decode: ") + tjGetErrorStr2(handle_);
    return false;
  }
  return true;
}

}  // namespace divsnav::hw
