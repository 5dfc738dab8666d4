// Kernel tests (run in the qemu guest, label "kernel"): the V4L2 camera backend against the
// real vivid driver, frames injected through vivid's HDMI output → capture loopback.
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <ctime>
#include <memory>
#include <utility>
#include <vector>

#include "allocation_counter.h"
#include "divsnav/common/clock.h"
#include "divsnav/hardware/v4l2_camera.h"
#include "vivid_loopback.h"

namespace divsnav::hw {
namespace {

using test::VividLoopback;
constexpr int kW = VividLoopback::kWidth;
constexpr int kH = VividLoopback::kHeight;

// Gray pattern k: distinct for every k, texture in both directions.
std::vector<std::uint8_t> grayPattern(int k) {
  std::vector<std::uint8_t> img(static_cast<std::size_t>(kW * kH));
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      img[static_cast<std::size_t>(y * kW + x)] = static_cast<std::uint8_t>(x + 3 * y + 77 * k);
  return img;
}

// The same pattern as the Y bytes of a YUYV image, with chroma bytes that differ from it.
std::vector<std::uint8_t> yuyvOf(const std::vector<std::uint8_t>& gray) {
  std::vector<std::uint8_t> yuyv(gray.size() * 2);
  for (std::size_t i = 0; i < gray.size(); ++i) {
    yuyv[2 * i] = gray[i];
    yuyv[2 * i + 1] = static_cast<std::uint8_t>(i % 2 == 0 ? 90 : 170);
  }
  return yuyv;
}

bool sameImage(const core::ImageView& v, const std::vector<std::uint8_t>& img) {
  if (!v.valid() || v.width != kW || v.height != kH)
    return false;
  for (int y = 0; y < kH; ++y)
    if (std::memcmp(v.row(y), &img[static_cast<std::size_t>(y * kW)], kW) != 0)
      return false;
  return true;
}

// Reads frames until one equals img (at most max_frames); records every timestamp/sequence.
// With \a out, through readInto(): every frame must then be in \a out.
bool readUntil(V4l2Camera& cam, const std::vector<std::uint8_t>& img, int max_frames,
               std::vector<std::int64_t>& stamps, std::vector<std::uint64_t>& seqs,
               std::vector<std::uint8_t>* out = nullptr) {
  for (int i = 0; i < max_frames; ++i) {
    CameraFrame f{};
    const Status s = out != nullptr ? cam.readInto(f, 2000, std::span(*out)) : cam.read(f, 2000);
    if (s != Status::kOk) {
      ADD_FAILURE() << "read: status " << static_cast<int>(s) << " " << cam.lastError();
      return false;
    }
    if (out != nullptr && (f.image.data != out->data() || f.image.stride_bytes != kW)) {
      ADD_FAILURE() << "readInto: the frame is not in the given buffer";
      return false;
    }
    stamps.push_back(f.timestamp_ns);
    seqs.push_back(f.sequence);
    if (sameImage(f.image, img))
      return true;
  }
  return false;
}

class VividCamera : public ::testing::Test {
 protected:
  void TearDown() override {
    if (camera_)
      camera_->cleanup();
    loop_.close();
  }
  // Loopback in fourcc, one first frame on the cable, camera configured and streaming.
  void start(std::uint32_t code, PixelFormat format, const std::string& device = "0") {
    start(code, std::vector<PixelFormat>{format}, device);
  }
  void start(std::uint32_t code, std::vector<PixelFormat> formats, const std::string& device) {
    ASSERT_TRUE(loop_.open(code)) << loop_.error();
    ASSERT_TRUE(loop_.show(code == V4L2_PIX_FMT_YUYV ? yuyvOf(grayPattern(0)) : grayPattern(0)))
        << loop_.error();
    camera_ = std::make_unique<V4l2Camera>(V4l2CameraConfig{
        .device = device, .width = kW, .height = kH, .fps = 60, .formats = std::move(formats)});
    ASSERT_EQ(camera_->configure(), Status::kOk) << camera_->lastError();
    ASSERT_EQ(camera_->activate(), Status::kOk) << camera_->lastError();
  }
  // Injects patterns 1..n and checks each arrives bit-exact, with rising timestamps (into
  // \a out through readInto() when given).
  void expectPatternsArrive(std::uint32_t code, int n, std::vector<std::uint8_t>* out = nullptr) {
    std::vector<std::int64_t> stamps;
    std::vector<std::uint64_t> seqs;
    const std::int64_t t0 = divsnav::common::monotonicNowNs();
    for (int k = 1; k <= n; ++k) {
      const auto gray = grayPattern(k);
      ASSERT_TRUE(loop_.show(code == V4L2_PIX_FMT_YUYV ? yuyvOf(gray) : gray)) << loop_.error();
      EXPECT_TRUE(readUntil(*camera_, gray, 60, stamps, seqs, out))
          << "pattern " << k << " never arrived";
    }
    const std::int64_t t1 = divsnav::common::monotonicNowNs();
    ASSERT_GE(stamps.size(), static_cast<std::size_t>(n));
    for (std::size_t i = 1; i < stamps.size(); ++i) {
      EXPECT_GT(stamps[i], stamps[i - 1]) << "timestamp " << i << " not increasing";
      EXPECT_GT(seqs[i], seqs[i - 1]) << "sequence " << i << " not increasing";
    }
    // CLOCK_MONOTONIC (not REALTIME, hours away): the stamps fall inside the time the test took,
    // with 1 s of slack before and 100 ms after (vivid stamps the end of the frame period).
    EXPECT_GE(stamps.front(), t0 - 1'000'000'000);
    EXPECT_LE(stamps.back(), t1 + 100'000'000);
  }

  VividLoopback loop_;
  std::unique_ptr<V4l2Camera> camera_;
};

TEST_F(VividCamera, GreyFramesArriveBitExactWithMonotonicTimestamps) {
  // GIVEN vivid looping GREY 640x480 and the backend asking for GREY
  start(V4L2_PIX_FMT_GREY, PixelFormat::kGrey);
  EXPECT_EQ(camera_->width(), kW);
  EXPECT_EQ(camera_->height(), kH);
  EXPECT_EQ(camera_->pixelFormat(), PixelFormat::kGrey);
  // WHEN five distinct images are injected THEN each arrives bit-exact, stamps rising
  expectPatternsArrive(V4L2_PIX_FMT_GREY, 5);
}

TEST_F(VividCamera, YuyvFramesArriveAsTheirExactLumaPlane) {
  // GIVEN vivid looping YUYV and the backend asking for YUYV
  start(V4L2_PIX_FMT_YUYV, PixelFormat::kYuyv);
  EXPECT_EQ(camera_->pixelFormat(), PixelFormat::kYuyv);
  // WHEN five images are injected THEN their Y planes arrive bit-exact
  expectPatternsArrive(V4L2_PIX_FMT_YUYV, 5);
}

TEST_F(VividCamera, ReadIntoPutsGreyAndYuyvFramesIntoTheCallersBuffer) {
  // GIVEN vivid looping GREY, then YUYV, and a caller's buffer of the frame's size
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kW * kH), 0);
  start(V4L2_PIX_FMT_GREY, PixelFormat::kGrey);
  // WHEN frames are read into it THEN each is there, bit-exact (GREY: the copy out of the
  // driver's buffer, which goes back to the driver at once)
  expectPatternsArrive(V4L2_PIX_FMT_GREY, 3, &out);
  // AND the driver keeps streaming: no buffer is held between reads
  for (int i = 0; i < 8; ++i) {
    CameraFrame f{};
    ASSERT_EQ(camera_->readInto(f, 2000, std::span(out)), Status::kOk) << camera_->lastError();
  }
  camera_->cleanup();
  loop_.close();
  start(V4L2_PIX_FMT_YUYV, PixelFormat::kYuyv);
  // AND YUYV's luma conversion writes straight into it
  expectPatternsArrive(V4L2_PIX_FMT_YUYV, 3, &out);
  // AND a buffer too small is not written: the frame is where read() puts it
  std::vector<std::uint8_t> small(16, 0);
  CameraFrame f{};
  ASSERT_EQ(camera_->readInto(f, 2000, std::span(small)), Status::kOk);
  EXPECT_NE(f.image.data, small.data());
  EXPECT_EQ(small, std::vector<std::uint8_t>(16, 0));
}

TEST_F(VividCamera, FallsBackToTheNextPreferredFormatAndReportsTheFrameInterval) {
  // GIVEN a device without MJPEG and a preference MJPEG, then GREY
  start(V4L2_PIX_FMT_GREY, {PixelFormat::kMjpeg, PixelFormat::kGrey}, "0");
  // THEN GREY is used, and the interval is 640x480p60's (1001 * 1000 / 60 us, ~16.7 ms)
  EXPECT_EQ(camera_->pixelFormat(), PixelFormat::kGrey);
  EXPECT_GT(camera_->frameIntervalNs(), 16'000'000);
  EXPECT_LT(camera_->frameIntervalNs(), 17'500'000);
  expectPatternsArrive(V4L2_PIX_FMT_GREY, 1);
}

TEST_F(VividCamera, SteadyStateReadAllocatesNothing) {
  for (const auto& [code, format] : {std::pair{V4L2_PIX_FMT_GREY, PixelFormat::kGrey},
                                     std::pair{V4L2_PIX_FMT_YUYV, PixelFormat::kYuyv}}) {
    // GIVEN a streaming camera, warmed up
    start(code, format);
    expectPatternsArrive(code, 1);
    // WHEN 30 frames are read
    std::uint64_t allocations = 0;
    int frames = 0;
    for (int i = 0; i < 30; ++i) {
      CameraFrame f{};
      const std::uint64_t before = test::threadAllocations();
      const Status st = camera_->read(f, 2000);
      allocations += test::threadAllocations() - before;
      frames += st == Status::kOk ? 1 : 0;
    }
    // THEN all arrived and read() made no heap allocation (real-time path)
    EXPECT_EQ(frames, 30) << pixelFormatName(format);
    EXPECT_EQ(allocations, 0u) << pixelFormatName(format);
    camera_->cleanup();
    loop_.close();
  }
}

TEST_F(VividCamera, ByIdSymlinkIsResolvedToTheNode) {
  // GIVEN a /dev/v4l/by-id style symlink to the capture node (no udev in the guest)
  mkdir("/dev/v4l", 0755);
  mkdir("/dev/v4l/by-id", 0755);
  const char* link = "/dev/v4l/by-id/usb-divsnav_Test_Camera-video-index0";
  unlink(link);
  ASSERT_TRUE(loop_.open(V4L2_PIX_FMT_GREY)) << loop_.error();
  ASSERT_EQ(symlink(loop_.capturePath().c_str(), link), 0);
  loop_.close();
  // WHEN the camera is opened by that name THEN it streams from the node it points at
  start(V4L2_PIX_FMT_GREY, PixelFormat::kGrey, link);
  EXPECT_EQ(camera_->devicePath(), loop_.capturePath());
  expectPatternsArrive(V4L2_PIX_FMT_GREY, 1);
}

TEST_F(VividCamera, StallGivesTimeoutAndFramesResume) {
  // GIVEN a streaming camera
  start(V4L2_PIX_FMT_GREY, PixelFormat::kGrey);
  expectPatternsArrive(V4L2_PIX_FMT_GREY, 1);
  // WHEN the driver stops delivering (vivid drops 100 % of the buffers)
  ASSERT_TRUE(loop_.setControl("Percentage of Dropped Buffers", 100)) << loop_.error();
  // THEN, once the frames already captured are drained, read() times out
  Status s = Status::kOk;
  for (int i = 0; i < 10 && s == Status::kOk; ++i) {
    CameraFrame f{};
    s = camera_->read(f, 300);
  }
  EXPECT_EQ(s, Status::kTimeout);
  CameraFrame f{};
  EXPECT_EQ(camera_->read(f, 300), Status::kTimeout);
  EXPECT_GE(camera_->stats().timeouts, 2u);
  // WHEN the driver delivers again THEN frames resume, still bit-exact
  ASSERT_TRUE(loop_.setControl("Percentage of Dropped Buffers", 0)) << loop_.error();
  expectPatternsArrive(V4L2_PIX_FMT_GREY, 1);
  // AND the frames lost during the stall show up as a gap in the numbering
  EXPECT_GT(camera_->stats().dropped, 0u);
}

TEST_F(VividCamera, UnplugGivesDisconnectedAndTheCameraIsReopenedWhenItReturns) {
  // GIVEN a streaming camera
  start(V4L2_PIX_FMT_GREY, PixelFormat::kGrey);
  expectPatternsArrive(V4L2_PIX_FMT_GREY, 1);
  // WHEN the device is unplugged (vivid's Disconnect control: ENODEV from then on)
  ASSERT_TRUE(loop_.setControl("Disconnect", 0)) << loop_.error();
  // THEN read() reports kDisconnected (frames already dequeued may come first)
  Status s = Status::kOk;
  for (int i = 0; i < 10 && s == Status::kOk; ++i) {
    CameraFrame f{};
    s = camera_->read(f, 500);
  }
  ASSERT_EQ(s, Status::kDisconnected) << camera_->lastError();
  EXPECT_EQ(camera_->stats().disconnects, 1u);
  // AND keeps doing so, pacing the caller by its timeout, while the device is gone
  CameraFrame f{};
  const std::int64_t t0 = divsnav::common::monotonicNowNs();
  EXPECT_EQ(camera_->read(f, 100), Status::kDisconnected);
  EXPECT_GE(divsnav::common::monotonicNowNs() - t0, 90'000'000);
  // WHEN the device comes back (module reloaded: a new device, same node name)
  loop_.close();
  std::string error;
  ASSERT_TRUE(test::reloadVivid(error)) << error;
  ASSERT_TRUE(loop_.open(V4L2_PIX_FMT_GREY)) << loop_.error();
  ASSERT_TRUE(loop_.show(grayPattern(0))) << loop_.error();
  // THEN read() reopens it and frames flow again, bit-exact, numbering still rising
  const auto gray = grayPattern(9);
  ASSERT_TRUE(loop_.show(gray)) << loop_.error();
  bool back = false;
  bool seen = false;
  for (int i = 0; i < 100 && !seen; ++i) {
    CameraFrame g{};
    const Status r = camera_->read(g, 500);
    if (r == Status::kOk) {
      back = true;
      seen = sameImage(g.image, gray);
    } else {
      ASSERT_EQ(r, Status::kDisconnected) << camera_->lastError();
      ASSERT_FALSE(back) << "disconnected again after coming back";
    }
  }
  EXPECT_TRUE(seen) << "no frame after the device came back: " << camera_->lastError();
  EXPECT_EQ(camera_->stats().reopens, 1u);
}

}  // namespace
}  // namespace divsnav::hw
