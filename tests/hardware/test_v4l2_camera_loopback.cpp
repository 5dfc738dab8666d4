// Kernel tests (run in the qemu guest, label "kernel"): the camera backend's MJPEG path against
// a real V4L2 device, v4l2loopback (vivid cannot capture MJPEG). The test is the writer: it
// encodes known images with libturbojpeg and writes them into the loopback node; the backend
// captures, decodes (scaled by the IDCT when downscaling) and must give those images back.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <turbojpeg.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "divsnav/hardware/v4l2_camera.h"

namespace divsnav::hw {
namespace {

constexpr int kW = 640;
constexpr int kH = 480;

// Smooth image k (JPEG keeps it within a few grey levels); images differ by 15 levels.
std::vector<std::uint8_t> smoothImage(int k) {
  std::vector<std::uint8_t> img(static_cast<std::size_t>(kW * kH));
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      img[static_cast<std::size_t>(y * kW + x)] =
          static_cast<std::uint8_t>(10 + x / 6 + y / 6 + 15 * k);
  return img;
}

std::vector<std::uint8_t> encodeJpeg(const std::vector<std::uint8_t>& img) {
  tjhandle tj = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  const int rc =
      tjCompress2(tj, img.data(), kW, kW, kH, TJPF_GRAY, &jpeg, &size, TJSAMP_GRAY, 95, 0);
  std::vector<std::uint8_t> out;
  if (rc == 0)
    out.assign(jpeg, jpeg + size);
  tjFree(jpeg);
  tjDestroy(tj);
  return out;
}

// 2x2 mean of img (the reference for a 1/2-scale decode).
std::vector<std::uint8_t> halve(const std::vector<std::uint8_t>& img) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kW / 2 * kH / 2));
  for (int y = 0; y < kH / 2; ++y)
    for (int x = 0; x < kW / 2; ++x) {
      const auto at = [&](int xx, int yy) {
        return int{img[static_cast<std::size_t>(yy * kW + xx)]};
      };
      out[static_cast<std::size_t>(y * (kW / 2) + x)] =
          static_cast<std::uint8_t>((at(2 * x, 2 * y) + at(2 * x + 1, 2 * y) +
                                     at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1) + 2) /
                                    4);
    }
  return out;
}

int maxAbsDiff(const core::ImageView& v, const std::vector<std::uint8_t>& ref) {
  int worst = 0;
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x)
      worst = std::max(
          worst, std::abs(int{v.row(y)[x]} - int{ref[static_cast<std::size_t>(y * v.width + x)]}));
  return worst;
}

class LoopbackMjpeg : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* dev = std::getenv("DIVSNAV_V4L2LOOPBACK_DEVICE");
    ASSERT_NE(dev, nullptr) << "DIVSNAV_V4L2LOOPBACK_DEVICE not set: not in the kernel-test guest?";
    device_ = dev;
    // The writer side: MJPEG 640x480; the first frame makes the device ready for capture.
    writer_ = ::open(device_.c_str(), O_RDWR | O_CLOEXEC);
    ASSERT_GE(writer_, 0) << device_;
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    f.fmt.pix.width = kW;
    f.fmt.pix.height = kH;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_MJPEG;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    ASSERT_EQ(::ioctl(writer_, VIDIOC_S_FMT, &f), 0);
    ASSERT_EQ(f.fmt.pix.pixelformat, static_cast<std::uint32_t>(V4L2_PIX_FMT_MJPEG));
    write(encodeJpeg(smoothImage(0)));
  }
  void TearDown() override {
    if (camera_)
      camera_->cleanup();
    if (writer_ >= 0)
      ::close(writer_);
  }
  void write(const std::vector<std::uint8_t>& bytes) {
    ASSERT_FALSE(bytes.empty());
    ASSERT_EQ(::write(writer_, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  }
  void startCamera(int width, int height) {
    camera_ = std::make_unique<V4l2Camera>(
        V4l2CameraConfig{.device = device_,
                         .width = width,
                         .height = height,
                         .fps = 0,
                         .formats = {PixelFormat::kGrey, PixelFormat::kYuyv, PixelFormat::kMjpeg}});
    ASSERT_EQ(camera_->configure(), Status::kOk) << camera_->lastError();
    ASSERT_EQ(camera_->activate(), Status::kOk) << camera_->lastError();
    // v4l2loopback hands a new reader the frame written last (image 0, from SetUp) first.
    CameraFrame f{};
    ASSERT_EQ(camera_->read(f, 2000), Status::kOk) << camera_->lastError();
    const auto first = smoothImage(0);
    EXPECT_LE(maxAbsDiff(f.image, width == kW ? first : halve(first)), 6);
  }
  // Writes one frame and reads the frame it becomes.
  Status writeAndRead(const std::vector<std::uint8_t>& jpeg, CameraFrame& frame) {
    write(jpeg);
    return camera_->read(frame, 2000);
  }

  std::string device_;
  int writer_ = -1;
  std::unique_ptr<V4l2Camera> camera_;
};

TEST_F(LoopbackMjpeg, HalfSizeRequestUsesTheScaledDecode) {
  // GIVEN a 640x480 MJPEG stream and a camera wanting 320x240 (MJPEG the only format offered)
  startCamera(320, 240);
  EXPECT_EQ(camera_->pixelFormat(), PixelFormat::kMjpeg);
  ASSERT_EQ(camera_->width(), 320);
  ASSERT_EQ(camera_->height(), 240);
  // WHEN images 1..3 are written
  for (int k = 1; k <= 3; ++k) {
    const auto img = smoothImage(k);
    CameraFrame f{};
    ASSERT_EQ(writeAndRead(encodeJpeg(img), f), Status::kOk) << camera_->lastError();
    // THEN each comes back as its 2x2 mean, within JPEG error (images differ by 15 levels)
    ASSERT_EQ(f.image.width, 320);
    ASSERT_EQ(f.image.height, 240);
    EXPECT_LE(maxAbsDiff(f.image, halve(img)), 6) << "image " << k;
  }
  EXPECT_EQ(camera_->stats().decode_errors, 0u);
}

TEST_F(LoopbackMjpeg, FullSizeDecodeGivesTheImageBack) {
  // GIVEN the stream and a camera wanting its full size
  startCamera(kW, kH);
  ASSERT_EQ(camera_->width(), kW);
  // WHEN image 2 is written THEN it comes back within JPEG error
  const auto img = smoothImage(2);
  CameraFrame f{};
  ASSERT_EQ(writeAndRead(encodeJpeg(img), f), Status::kOk) << camera_->lastError();
  EXPECT_LE(maxAbsDiff(f.image, img), 6);
}

TEST_F(LoopbackMjpeg, ReadIntoDecodesStraightIntoTheCallersBuffer) {
  // GIVEN the stream, a camera wanting its full size and a caller's buffer of that size
  startCamera(kW, kH);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kW) * kH, 0);
  // WHEN image 3 is written and read into the buffer
  const auto img = smoothImage(3);
  write(encodeJpeg(img));
  CameraFrame f{};
  ASSERT_EQ(camera_->readInto(f, 2000, std::span(out)), Status::kOk) << camera_->lastError();
  // THEN the decoded frame is in the buffer, within JPEG error
  EXPECT_EQ(f.image.data, out.data());
  EXPECT_EQ(f.image.stride_bytes, kW);
  EXPECT_LE(maxAbsDiff(f.image, img), 6);
}

TEST_F(LoopbackMjpeg, CorruptFrameIsCountedAndSkipped) {
  // GIVEN a streaming MJPEG camera
  startCamera(kW, kH);
  CameraFrame f{};
  // WHEN a frame of garbage is written
  const std::vector<std::uint8_t> garbage(5000, 0x5a);
  // THEN read() gives no frame for it (times out) and counts a decode error
  write(garbage);
  EXPECT_EQ(camera_->read(f, 500), Status::kTimeout);
  EXPECT_EQ(camera_->stats().decode_errors, 1u);
  // AND the next good frame comes through
  const auto img = smoothImage(3);
  ASSERT_EQ(writeAndRead(encodeJpeg(img), f), Status::kOk) << camera_->lastError();
  EXPECT_LE(maxAbsDiff(f.image, img), 6);
}

}  // namespace
}  // namespace divsnav::hw
