// Host-only tests of the camera backend's pure parts: format choice, YUYV → Y, MJPEG → gray
// (against images encoded here with libturbojpeg), and the backend's refusal of bad devices.
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <turbojpeg.h>

#include <cstdint>
#include <cstdlib>
#include <vector>

#include "divsnav/hardware/mjpeg_decoder.h"
#include "divsnav/hardware/pixel_format.h"
#include "divsnav/hardware/v4l2_camera.h"

namespace divsnav::hw {
namespace {

TEST(PixelFormat, FourccCodesAreTheV4l2Ones) {
  // GIVEN the three formats THEN their codes are V4L2's (built here from the letters)
  EXPECT_EQ(fourcc(PixelFormat::kGrey), v4l2_fourcc('G', 'R', 'E', 'Y'));
  EXPECT_EQ(fourcc(PixelFormat::kYuyv), v4l2_fourcc('Y', 'U', 'Y', 'V'));
  EXPECT_EQ(fourcc(PixelFormat::kMjpeg), v4l2_fourcc('M', 'J', 'P', 'G'));
  // AND both MJPG and JPEG are decoded as MJPEG, unknown codes are refused
  EXPECT_EQ(pixelFormatFromFourcc(v4l2_fourcc('J', 'P', 'E', 'G')), PixelFormat::kMjpeg);
  EXPECT_FALSE(pixelFormatFromFourcc(v4l2_fourcc('N', 'V', '1', '2')).has_value());
}

TEST(PixelFormat, ChoosesTheFirstPreferredFormatTheDeviceOffers) {
  const std::uint32_t webcam[] = {v4l2_fourcc('M', 'J', 'P', 'G'), v4l2_fourcc('Y', 'U', 'Y', 'V')};
  const PixelFormat gray_first[] = {PixelFormat::kGrey, PixelFormat::kYuyv, PixelFormat::kMjpeg};
  const PixelFormat mjpeg_first[] = {PixelFormat::kMjpeg, PixelFormat::kYuyv};
  const PixelFormat grey_only[] = {PixelFormat::kGrey};
  // GIVEN a webcam offering MJPG and YUYV
  // WHEN GREY is preferred but missing THEN YUYV, the next preference, is chosen
  EXPECT_EQ(choosePixelFormat(webcam, gray_first), PixelFormat::kYuyv);
  // WHEN MJPEG is preferred THEN MJPEG, although the device lists it first anyway
  EXPECT_EQ(choosePixelFormat(webcam, mjpeg_first), PixelFormat::kMjpeg);
  // WHEN only GREY is acceptable THEN nothing is chosen
  EXPECT_FALSE(choosePixelFormat(webcam, grey_only).has_value());
  // AND a device offering nothing gives nothing
  EXPECT_FALSE(choosePixelFormat({}, gray_first).has_value());
}

TEST(PixelFormat, YuyvToGrayKeepsTheLumaBytesAndHonoursStrides) {
  // GIVEN a 4x2 YUYV image with 2 bytes of row padding (stride 10), written out by hand
  const std::uint8_t yuyv[] = {
      10, 200, 11, 201, 12, 202, 13, 203, 0xee, 0xee,  // row 0: Y = 10 11 12 13
      20, 100, 21, 101, 22, 102, 23, 103, 0xee, 0xee,  // row 1: Y = 20 21 22 23
  };
  // WHEN converted into a gray image with stride 5
  std::uint8_t gray[10];
  std::fill(std::begin(gray), std::end(gray), 0x55);
  yuyvToGray(yuyv, 10, gray, 5, 4, 2);
  // THEN each row holds the Y bytes and the padding column is untouched
  const std::uint8_t expected[] = {10, 11, 12, 13, 0x55, 20, 21, 22, 23, 0x55};
  EXPECT_TRUE(std::equal(std::begin(gray), std::end(gray), std::begin(expected)));
}

TEST(PixelFormat, MjpegScaleIsTheSmallestThatStillCoversTheWantedSize) {
  // GIVEN frames larger than wanted THEN the largest denominator whose image is big enough
  EXPECT_EQ(mjpegScaleDenominator(1280, 960, 640, 480), 2);
  EXPECT_EQ(mjpegScaleDenominator(1920, 1080, 320, 240), 4);  // 1/8 would be 240x135
  EXPECT_EQ(mjpegScaleDenominator(640, 480, 80, 60), 8);
  EXPECT_EQ(mjpegScaleDenominator(641, 481, 321, 241), 2);  // sizes round up
  // AND no downscale when it would fall short of the wanted size
  EXPECT_EQ(mjpegScaleDenominator(640, 480, 640, 480), 1);
  EXPECT_EQ(mjpegScaleDenominator(1000, 480, 640, 480), 1);
}

// A smooth, textured 8-bit test image (JPEG keeps such images within a few grey levels).
std::vector<std::uint8_t> testImage(int w, int h) {
  std::vector<std::uint8_t> img(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img[static_cast<std::size_t>(y * w + x)] = static_cast<std::uint8_t>(40 + 2 * x + y);
  return img;
}

std::vector<std::uint8_t> encodeGrayJpeg(const std::vector<std::uint8_t>& img, int w, int h) {
  tjhandle tj = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  const int rc = tjCompress2(tj, img.data(), w, w, h, TJPF_GRAY, &jpeg, &size, TJSAMP_GRAY, 100,
                             TJFLAG_ACCURATEDCT);
  std::vector<std::uint8_t> out;
  if (rc == 0)
    out.assign(jpeg, jpeg + size);
  tjFree(jpeg);
  tjDestroy(tj);
  return out;
}

int maxAbsDiff(const std::uint8_t* a, const std::uint8_t* b, std::size_t n) {
  int worst = 0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, std::abs(int{a[i]} - int{b[i]}));
  return worst;
}

TEST(MjpegDecoder, DecodesAKnownImageToGray) {
  // GIVEN a 64x48 image encoded as a quality-100 grayscale JPEG
  const auto img = testImage(64, 48);
  const auto jpeg = encodeGrayJpeg(img, 64, 48);
  ASSERT_FALSE(jpeg.empty());
  MjpegDecoder decoder;
  ASSERT_TRUE(decoder.init());
  int w = 0, h = 0;
  ASSERT_TRUE(decoder.readSize(jpeg.data(), jpeg.size(), w, h));
  EXPECT_EQ(w, 64);
  EXPECT_EQ(h, 48);
  // WHEN decoded at full size into a padded buffer (stride 70)
  std::vector<std::uint8_t> out(70 * 48, 0);
  ASSERT_TRUE(decoder.decode(jpeg.data(), jpeg.size(), 1, out.data(), 70, 64, 48))
      << decoder.lastError();
  // THEN every pixel is within 2 grey levels of the original
  int worst = 0;
  for (int y = 0; y < 48; ++y)
    worst = std::max(worst, maxAbsDiff(&out[static_cast<std::size_t>(y * 70)],
                                       &img[static_cast<std::size_t>(y * 64)], 64));
  EXPECT_LE(worst, 2);
}

TEST(MjpegDecoder, ScaledDecodeMatchesABoxDownscale) {
  // GIVEN the same kind of image, 64x48
  const auto img = testImage(64, 48);
  const auto jpeg = encodeGrayJpeg(img, 64, 48);
  ASSERT_FALSE(jpeg.empty());
  MjpegDecoder decoder;
  ASSERT_TRUE(decoder.init());
  // WHEN decoded at 1/2
  std::vector<std::uint8_t> half(32 * 24);
  ASSERT_TRUE(decoder.decode(jpeg.data(), jpeg.size(), 2, half.data(), 32, 32, 24))
      << decoder.lastError();
  // THEN it is within 3 grey levels of the 2x2 mean of the original
  std::vector<std::uint8_t> box(32 * 24);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x) {
      const auto at = [&](int xx, int yy) {
        return int{img[static_cast<std::size_t>(yy * 64 + xx)]};
      };
      box[static_cast<std::size_t>(y * 32 + x)] =
          static_cast<std::uint8_t>((at(2 * x, 2 * y) + at(2 * x + 1, 2 * y) +
                                     at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1) + 2) /
                                    4);
    }
  EXPECT_LE(maxAbsDiff(half.data(), box.data(), half.size()), 3);
}

TEST(MjpegDecoder, RefusesGarbageAndWrongSizesWithAReason) {
  MjpegDecoder decoder;
  ASSERT_TRUE(decoder.init());
  std::vector<std::uint8_t> out(64 * 48);
  // GIVEN bytes that are no JPEG THEN decode fails and says why
  const std::vector<std::uint8_t> garbage(500, 0x42);
  EXPECT_FALSE(decoder.decode(garbage.data(), garbage.size(), 1, out.data(), 64, 64, 48));
  EXPECT_FALSE(decoder.lastError().empty());
  // GIVEN a valid 64x48 JPEG WHEN the caller expects 32x24 at full scale THEN it fails
  const auto jpeg = encodeGrayJpeg(testImage(64, 48), 64, 48);
  EXPECT_FALSE(decoder.decode(jpeg.data(), jpeg.size(), 1, out.data(), 32, 32, 24));
  // AND an impossible scale is refused
  EXPECT_FALSE(decoder.decode(jpeg.data(), jpeg.size(), 3, out.data(), 64, 64, 48));
  // AND an empty buffer is refused
  EXPECT_FALSE(decoder.decode(jpeg.data(), 0, 1, out.data(), 64, 64, 48));
}

TEST(V4l2Camera, MissingDeviceIsReportedAsDisconnected) {
  // GIVEN a device path that does not exist
  V4l2Camera camera({.device = "/dev/divsnav-no-such-camera"});
  // WHEN configured THEN kDisconnected, with the path in the message
  EXPECT_EQ(camera.configure(), Status::kDisconnected);
  EXPECT_NE(camera.lastError().find("/dev/divsnav-no-such-camera"), std::string::npos);
  EXPECT_EQ(camera.lifecycle(), Lifecycle::kUnconfigured);
}

TEST(V4l2Camera, NonV4l2DeviceIsRefused) {
  // GIVEN a character device that is no camera
  V4l2Camera camera({.device = "/dev/null"});
  // THEN configure fails with an error, not a crash
  EXPECT_EQ(camera.configure(), Status::kError);
  EXPECT_FALSE(camera.lastError().empty());
}

TEST(V4l2Camera, BadSettingsAndOutOfOrderCallsAreRefused) {
  // GIVEN a buffer count out of range THEN configure refuses before any I/O
  V4l2Camera one_buffer({.device = "/dev/null", .buffer_count = 1});
  EXPECT_EQ(one_buffer.configure(), Status::kError);
  EXPECT_NE(one_buffer.lastError().find("buffer_count"), std::string::npos);
  // GIVEN an unconfigured camera THEN read and activate are refused
  V4l2Camera camera({});
  CameraFrame frame{};
  EXPECT_EQ(camera.read(frame, 0), Status::kError);
  EXPECT_EQ(camera.activate(), Status::kError);
  // AND deactivate/cleanup on it are harmless
  EXPECT_EQ(camera.deactivate(), Status::kOk);
  camera.cleanup();
}

}  // namespace
}  // namespace divsnav::hw
