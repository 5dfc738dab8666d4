// The capture thread (runCapture) against a scripted camera: which frames count as frames
// (the camera_stale input) and when a camera is closed and opened again.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "daemon_channels.h"
#include "device_threads.h"
#include "divsnav/hardware/camera.h"
#include "divsnav/hardware/clock.h"

namespace divsnav::daemon {
namespace {

using namespace std::chrono_literals;

constexpr int kWidth = 64;
constexpr int kHeight = 48;

/// A camera that delivers frames of a given size, or nothing (each read then waits its
/// timeout, as a driver's would), and counts its opens.
class ScriptedCamera final : public hw::Camera {
 public:
  enum class Behaviour { kFrames, kSilent };
  ScriptedCamera(Behaviour behaviour, int width, int height)
      : behaviour_(behaviour),
        width_(width),
        height_(height),
        pixels_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 7) {}

  hw::Status configure() override {
    opens_.fetch_add(1);
    return hw::Status::kOk;
  }
  hw::Status activate() override { return hw::Status::kOk; }
  hw::Status read(hw::CameraFrame& frame, int timeout_ms) override {
    if (behaviour_ == Behaviour::kSilent) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return hw::Status::kTimeout;
    }
    std::this_thread::sleep_for(10ms);  // 100 frames a second
    std::fill(pixels_.begin(), pixels_.end(), static_cast<std::uint8_t>(sequence_ * 7 + 3));
    frame.image = core::ImageView{pixels_.data(), width_, height_, width_};
    frame.timestamp_ns = clock_.nowNs();
    frame.sequence = sequence_++;
    return hw::Status::kOk;
  }
  hw::Status deactivate() override { return hw::Status::kOk; }
  void cleanup() override {}
  [[nodiscard]] int width() const override { return width_; }
  [[nodiscard]] int height() const override { return height_; }
  [[nodiscard]] const std::string& lastError() const override { return error_; }

  [[nodiscard]] int opens() const { return opens_.load(); }

 private:
  Behaviour behaviour_;
  int width_;
  int height_;
  std::vector<std::uint8_t> pixels_;
  hw::MonotonicClock clock_;
  std::uint64_t sequence_ = 0;
  std::atomic<int> opens_{0};
  std::string error_;
};

/// Runs the capture thread on \a camera for \a duration; frames are handed back to the pool
/// at once (a fast estimation thread).
struct CaptureRun {
  Channels channels;
  FramePool pool;
  DeviceHealth health;
  hw::MonotonicClock clock;
  std::uint64_t frames_received = 0;

  void run(hw::Camera& camera, std::chrono::milliseconds duration, std::int64_t stall_reopen_ns) {
    pool.allocate(kWidth, kHeight);
    for (std::uint8_t i = 0; i < kFramePoolSize; ++i) {
      (void)channels.free_frames.tryPush(i);
    }
    std::thread capture(
        [&] { runCapture(channels, camera, clock, pool, health, 20, stall_reopen_ns); });
    const auto end = std::chrono::steady_clock::now() + duration;
    while (std::chrono::steady_clock::now() < end) {
      PooledFrame frame;
      while (channels.frames.tryPop(frame)) {
        ++frames_received;
        (void)channels.free_frames.tryPush(frame.slot);
      }
      std::this_thread::sleep_for(2ms);
    }
    channels.stop.store(true);
    capture.join();
  }
};

TEST(CaptureThread, FramesOfThePoolsSizeCountAndTheCameraStaysOpen) {
  ScriptedCamera camera(ScriptedCamera::Behaviour::kFrames, kWidth, kHeight);
  CaptureRun run;
  run.run(camera, 500ms, 1'000'000'000);
  EXPECT_GT(run.frames_received, 20U);
  EXPECT_GT(run.channels.last_frame_ns.load(), 0);
  EXPECT_EQ(run.channels.frames_dropped.load(), 0U);
  EXPECT_EQ(camera.opens(), 1);
}

TEST(CaptureThread, EachFrameLandsInItsOwnSlotAndAFullPoolDropsWithoutLosingSlots) {
  // GIVEN the capture thread and an estimation thread that holds every frame it gets for a
  // while (all slots taken: the pool is full), then hands them back
  ScriptedCamera camera(ScriptedCamera::Behaviour::kFrames, kWidth, kHeight);
  Channels channels;
  FramePool pool;
  DeviceHealth health;
  hw::MonotonicClock clock;
  pool.allocate(kWidth, kHeight);
  for (std::uint8_t i = 0; i < kFramePoolSize; ++i) {
    (void)channels.free_frames.tryPush(i);
  }
  std::thread capture(
      [&] { runCapture(channels, camera, clock, pool, health, 20, 1'000'000'000); });
  std::vector<PooledFrame> held;
  std::uint64_t received = 0;
  const auto take = [&](std::chrono::milliseconds duration, bool give_back) {
    const auto end = std::chrono::steady_clock::now() + duration;
    while (std::chrono::steady_clock::now() < end) {
      PooledFrame frame;
      while (channels.frames.tryPop(frame)) {
        ++received;
        // THEN the slot holds that frame's pixels, whole
        const auto expected = static_cast<std::uint8_t>(frame.sequence * 7 + 3);
        const std::vector<std::uint8_t>& pixels = pool.pixels[frame.slot];
        EXPECT_EQ(std::count(pixels.begin(), pixels.end(), expected),
                  static_cast<std::ptrdiff_t>(pixels.size()))
            << "frame " << frame.sequence << " in slot " << int{frame.slot};
        if (give_back) {
          (void)channels.free_frames.tryPush(frame.slot);
        } else {
          held.push_back(frame);
        }
      }
      std::this_thread::sleep_for(2ms);
    }
  };
  // WHEN the estimation thread keeps every frame for 300 ms
  take(300ms, false);
  // THEN it got one frame per slot, and the camera's other frames were dropped and counted
  EXPECT_EQ(received, static_cast<std::uint64_t>(kFramePoolSize));
  EXPECT_GT(channels.frames_dropped.load(), 5U);
  // AND once it hands them back, frames flow again through every slot (none was lost)
  for (const PooledFrame& f : held) {
    (void)channels.free_frames.tryPush(f.slot);
  }
  received = 0;
  take(300ms, true);
  EXPECT_GT(received, 15U);
  channels.stop.store(true);
  capture.join();
}

TEST(CaptureThread, FramesOfAnotherSizeAreNoFramesAndTheCameraIsOpenedAgain) {
  // A camera that came back at another size (another format, another device) must not look
  // alive: camera_stale stops the robot while divsd configures it afresh, once a second.
  ScriptedCamera camera(ScriptedCamera::Behaviour::kFrames, kWidth * 2, kHeight);
  CaptureRun run;
  run.run(camera, 2'500ms, 1'000'000'000);
  EXPECT_EQ(run.frames_received, 0U);
  EXPECT_EQ(run.channels.last_frame_ns.load(), 0) << "a useless frame counted as a frame";
  EXPECT_GT(run.channels.frames_dropped.load(), 0U);
  EXPECT_GE(camera.opens(), 3);  // at 0, 1 and 2 s
  EXPECT_LE(camera.opens(), 4);  // not faster than once a second
}

TEST(CaptureThread, ACameraOpenButSilentIsOpenedAgainAfterTheStallLimit) {
  ScriptedCamera camera(ScriptedCamera::Behaviour::kSilent, kWidth, kHeight);
  CaptureRun run;
  run.run(camera, 1'800ms, 200'000'000);
  // Open at 0, silent past 0.2 s: closed, opened again 1 s later (1.2 s), closed at 1.4 s.
  EXPECT_EQ(camera.opens(), 2);
  EXPECT_EQ(run.channels.last_frame_ns.load(), 0);
}

TEST(CaptureThread, ACameraSilentForLessThanTheStallLimitStaysOpen) {
  ScriptedCamera camera(ScriptedCamera::Behaviour::kSilent, kWidth, kHeight);
  CaptureRun run;
  run.run(camera, 800ms, 1'000'000'000);
  EXPECT_EQ(camera.opens(), 1);
}

}  // namespace
}  // namespace divsnav::daemon
