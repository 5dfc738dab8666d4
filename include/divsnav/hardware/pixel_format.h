#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace divsnav::hw {

/// \brief The camera pixel formats the V4L2 backend can turn into 8-bit gray.
enum class PixelFormat {
  kGrey,   ///< V4L2_PIX_FMT_GREY: 8-bit luma, used as is (no copy)
  kYuyv,   ///< V4L2_PIX_FMT_YUYV: packed 4:2:2, the Y bytes are extracted
  kMjpeg,  ///< V4L2_PIX_FMT_MJPEG: motion JPEG, decoded to gray with libturbojpeg
};

/// \brief The V4L2 fourcc code of \a format.
[[nodiscard]] std::uint32_t fourcc(PixelFormat format);

/// \brief The PixelFormat of a V4L2 fourcc code (MJPG and JPEG both map to kMjpeg), or nothing
/// when the backend cannot use that code.
[[nodiscard]] std::optional<PixelFormat> pixelFormatFromFourcc(std::uint32_t code);

/// \brief A printable name ("GREY", "YUYV", "MJPEG").
[[nodiscard]] const char* pixelFormatName(PixelFormat format);

/// \brief Picks the first format of \a preference that the device offers.
/// \param[in] offered    fourcc codes the device enumerates (VIDIOC_ENUM_FMT), in any order
/// \param[in] preference formats in order of preference
/// \return the chosen format, or nothing when the device offers none of them.
/// Pure function; real-time safe.
[[nodiscard]] std::optional<PixelFormat> choosePixelFormat(std::span<const std::uint32_t> offered,
                                                           std::span<const PixelFormat> preference);

/// \brief Copies the luma (Y) plane out of a packed YUYV image into an 8-bit gray image.
/// \param[in]  src               first byte of row 0 (Y0 U0 Y1 V0 ...)
/// \param[in]  src_stride_bytes  bytes between two source rows (>= 2 * width)
/// \param[out] dst               first pixel of gray row 0
/// \param[in]  dst_stride_bytes  bytes between two gray rows (>= width)
/// \param[in]  width, height     image size, pixels
/// No allocation; real-time safe.
void yuyvToGray(const std::uint8_t* src, std::ptrdiff_t src_stride_bytes, std::uint8_t* dst,
                std::ptrdiff_t dst_stride_bytes, int width, int height);

/// \brief The JPEG scale denominator (1, 2, 4 or 8) to decode a \a width x \a height MJPEG
/// frame with, so that the decoded image is as small as possible while still at least
/// \a wanted_width x \a wanted_height (libturbojpeg decodes 1/2, 1/4, 1/8 for much less work
/// than a full decode and a resize). 1 when no downscale fits. Pure function.
[[nodiscard]] int mjpegScaleDenominator(int width, int height, int wanted_width, int wanted_height);

}  // namespace divsnav::hw
