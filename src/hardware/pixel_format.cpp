#include "divsnav/hardware/pixel_format.h"

#include <linux/videodev2.h>

#include <algorithm>

namespace divsnav::hw {

std::uint32_t fourcc(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGrey:
      return V4L2_PIX_FMT_GREY;
    case PixelFormat::kYuyv:
      return V4L2_PIX_FMT_YUYV;
    case PixelFormat::kMjpeg:
      return V4L2_PIX_FMT_MJPEG;
  }
  return 0;
}

std::optional<PixelFormat> pixelFormatFromFourcc(std::uint32_t code) {
  switch (code) {
    case V4L2_PIX_FMT_GREY:
      return PixelFormat::kGrey;
    case V4L2_PIX_FMT_YUYV:
      return PixelFormat::kYuyv;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG:
      return PixelFormat::kMjpeg;
    default:
      return std::nullopt;
  }
}

const char* pixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGrey:
      return "GREY";
    case PixelFormat::kYuyv:
      return "YUYV";
    case PixelFormat::kMjpeg:
      return "MJPEG";
  }
  return "?";
}

std::optional<PixelFormat> choosePixelFormat(std::span<const std::uint32_t> offered,
                                             std::span<const PixelFormat> preference) {
  for (PixelFormat wanted : preference) {
    const bool found = std::any_of(offered.begin(), offered.end(), [wanted](std::uint32_t code) {
      return pixelFormatFromFourcc(code) == wanted;
    });
    if (found) {
      return wanted;
    }
  }
  return std::nullopt;
}

void yuyvToGray(const std::uint8_t* src, std::ptrdiff_t src_stride_bytes, std::uint8_t* dst,
                std::ptrdiff_t dst_stride_bytes, int width, int height) {
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* s = src + y * src_stride_bytes;
    std::uint8_t* d = dst + y * dst_stride_bytes;
    for (int x = 0; x < width; ++x) {
      d[x] = s[2 * static_cast<std::ptrdiff_t>(x)];
    }
  }
}

int mjpegScaleDenominator(int width, int height, int wanted_width, int wanted_height) {
  if (wanted_width <= 0 || wanted_height <= 0) {
    return 1;
  }
  for (int denominator : {8, 4, 2}) {
    // libturbojpeg rounds scaled sizes up (TJSCALED).
    const int w = (width + denominator - 1) / denominator;
    const int h = (height + denominator - 1) / denominator;
    if (w >= wanted_width && h >= wanted_height) {
      return denominator;
    }
  }
  return 1;
}

}  // namespace divsnav::hw
