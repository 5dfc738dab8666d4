#pragma once
// The robot around divsd in the kernel-test guest, as a test program plays it: the CAN side
// (vcan0: the firmware's encoder reports integrated into a pose, the operator's set-points,
// every set-point divsd sends), vivid's output node fed with the synthetic corridor seen from
// that pose, and gpio-sim's teach button. Shared by the guest test (test_divsd_guest.cpp) and
// the systemd boot test (tests/system).

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "divsnav_can.h"
#include "synthetic_corridor.h"
#include "vivid_loopback.h"
#include "vivid_output.h"

namespace divsnav::test {

using namespace std::chrono_literals;

constexpr std::uint32_t kNode = 1;
constexpr double kWheelRadiusM = 0.1;  // [can] left/right_wheel_radius_m (the defaults)
constexpr double kTrackWidthM = 0.4;   // [can] track_width_m
constexpr int kRenderW = 160;          // rendered size; upscaled ×4 to vivid's 640×480, and
constexpr int kRenderH = 120;          // divsd's [divs] downscale = 4 brings it back
constexpr int kScale = VividLoopback::kWidth / kRenderW;

inline std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// A SET_WHEEL_VELOCITY frame of the node that another sender (divsd) put on the bus.
struct ObservedSetpoint {
  std::int64_t t_ns = 0;  ///< steady_clock when the test read it
  double left_rad_s = 0.0;
  double right_rad_s = 0.0;
  [[nodiscard]] bool zero() const { return left_rad_s == 0.0 && right_rad_s == 0.0; }
};

/// The robot as the test sees it: a CAN_RAW socket on vcan0 (the node's frames), the pose
/// integrated from ENCODER_POSITIONS, the operator's set-points, every set-point divsd sends.
/// One thread; the members it shares are behind mutex_.
class CanSide {
 public:
  ~CanSide() { stop(); }
  bool start(const std::string& interface, std::string& error) {
    fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd_ < 0) {
      error = std::string("socket: ") + std::strerror(errno);
      return false;
    }
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, interface.c_str(), IFNAMSIZ - 1);
    if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
      error = "SIOCGIFINDEX " + interface + ": " + std::strerror(errno);
      return false;
    }
    can_filter filter{divsnav_can_id(kNode, 0), 0x7E0};
    ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
      error = std::string("bind: ") + std::strerror(errno);
      return false;
    }
    thread_ = std::thread([this] { run(); });
    return true;
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable())
      thread_.join();
    if (fd_ >= 0)
      ::close(fd_);
    fd_ = -1;
  }
  struct Pose {
    double x_m = 0, y_m = 0, yaw_rad = 0;
    double min_yaw_rad = 0;  ///< the smallest yaw since resetPose()
    bool valid = false;
  };
  Pose pose() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pose_;
  }
  /// The robot is put back at the route's start (the test's frame origin), turned by
  /// \a yaw_rad (positive: to the left).
  void resetPose(double yaw_rad = 0.0) {
    std::lock_guard<std::mutex> lock(mutex_);
    pose_.x_m = pose_.y_m = 0.0;
    pose_.yaw_rad = pose_.min_yaw_rad = yaw_rad;
  }
  /// Operator set-points at 50 Hz while \a on (this socket does not read its own frames back).
  void setOperator(bool on, double left_rad_s, double right_rad_s) {
    std::lock_guard<std::mutex> lock(mutex_);
    operator_on_ = on;
    op_left_ = left_rad_s;
    op_right_ = right_rad_s;
  }
  std::vector<ObservedSetpoint> setpointsSince(std::int64_t t_ns) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<ObservedSetpoint> out;
    for (const ObservedSetpoint& s : setpoints_)
      if (s.t_ns >= t_ns)
        out.push_back(s);
    return out;
  }
  std::int64_t lastEncoderNs() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_encoder_ns_;
  }

 private:
  void run() {
    std::int64_t next_send = nowNs();
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      ::poll(&p, 1, 5);
      can_frame f{};
      while (::recv(fd_, &f, sizeof f, MSG_DONTWAIT) == static_cast<ssize_t>(sizeof f))
        handle(f);
      const std::int64_t now = nowNs();
      if (now >= next_send) {
        next_send = now + 20'000'000;
        bool on;
        divsnav_can_set_wheel_velocity m{};
        {
          std::lock_guard<std::mutex> lock(mutex_);
          on = operator_on_;
          m.left_rad_s = static_cast<float>(op_left_);
          m.right_rad_s = static_cast<float>(op_right_);
        }
        if (on) {
          can_frame out{};
          out.can_id = divsnav_can_id(kNode, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY);
          out.len = divsnav_can_pack_set_wheel_velocity(&m, out.data);
          (void)::write(fd_, &out, sizeof out);
        }
      }
    }
  }
  void handle(const can_frame& f) {
    if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0)
      return;
    const std::uint32_t cmd = divsnav_can_command_of(f.can_id);
    const std::int64_t now = nowNs();
    std::lock_guard<std::mutex> lock(mutex_);
    if (cmd == DIVSNAV_CAN_CMD_ENCODER_POSITIONS) {
      divsnav_can_encoder_positions m{};
      if (!divsnav_can_unpack_encoder_positions(&m, f.data, f.len))
        return;
      last_encoder_ns_ = now;
      if (have_counts_) {
        // int32 difference: the counts wrap.
        const auto dl = static_cast<std::int32_t>(static_cast<std::uint32_t>(m.left_counts) -
                                                  static_cast<std::uint32_t>(left_counts_));
        const auto dr = static_cast<std::int32_t>(static_cast<std::uint32_t>(m.right_counts) -
                                                  static_cast<std::uint32_t>(right_counts_));
        const double sl = kWheelRadiusM * divsnav_can_counts_to_rad(dl);
        const double sr = kWheelRadiusM * divsnav_can_counts_to_rad(dr);
        const double ds = 0.5 * (sl + sr);
        const double dyaw = (sr - sl) / kTrackWidthM;
        pose_.x_m += ds * std::cos(pose_.yaw_rad + 0.5 * dyaw);
        pose_.y_m += ds * std::sin(pose_.yaw_rad + 0.5 * dyaw);
        pose_.yaw_rad += dyaw;
        pose_.min_yaw_rad = std::min(pose_.min_yaw_rad, pose_.yaw_rad);
      } else {
        // A fresh firmware counts from its own zero: the pose continues from here.
        have_counts_ = true;
      }
      pose_.valid = true;
      left_counts_ = m.left_counts;
      right_counts_ = m.right_counts;
    } else if (cmd == DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY) {
      divsnav_can_set_wheel_velocity m{};
      if (!divsnav_can_unpack_set_wheel_velocity(&m, f.data, f.len))
        return;
      setpoints_.push_back({now, m.left_rad_s, m.right_rad_s});
    }
  }

 public:
  /// A restarted firmware counts from zero again: forget the last counts.
  void forgetCounts() {
    std::lock_guard<std::mutex> lock(mutex_);
    have_counts_ = false;
  }

 private:
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mutex_;
  Pose pose_;
  bool have_counts_ = false;
  std::int32_t left_counts_ = 0, right_counts_ = 0;
  std::int64_t last_encoder_ns_ = 0;
  bool operator_on_ = false;
  double op_left_ = 0, op_right_ = 0;
  std::vector<ObservedSetpoint> setpoints_;
};

/// Renders the corridor at the robot's pose into vivid's output, ~25 frames/s, while enabled.
class FrameFeeder {
 public:
  FrameFeeder(VividOutput& loop, const CanSide& can) : loop_(loop), can_(can) {}
  ~FrameFeeder() { stop(); }
  void start() {
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable())
      thread_.join();
  }
  /// Stops writing frames; returns once the feeder no longer touches the loopback.
  void pause() {
    std::lock_guard<std::mutex> lock(mutex_);
    enabled_ = false;
  }
  void resume() {
    std::lock_guard<std::mutex> lock(mutex_);
    enabled_ = true;
  }
  std::string error() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return error_;
  }
  std::uint64_t frames() const { return frames_; }

 private:
  void run() {
    const eval::CorridorScene scene(7);
    std::vector<std::uint8_t> image(
        static_cast<std::size_t>(VividLoopback::kWidth * VividLoopback::kHeight));
    while (!stop_) {
      const auto t0 = std::chrono::steady_clock::now();
      const CanSide::Pose p = can_.pose();
      const cv::Mat small = scene.render(p.x_m, p.y_m, p.yaw_rad, kRenderW, kRenderH);
      for (int y = 0; y < VividLoopback::kHeight; ++y) {
        const std::uint8_t* src = small.ptr<std::uint8_t>(y / kScale);
        std::uint8_t* dst = &image[static_cast<std::size_t>(y * VividLoopback::kWidth)];
        for (int x = 0; x < VividLoopback::kWidth; ++x)
          dst[x] = src[x / kScale];
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (enabled_) {
          if (!loop_.show(image))
            error_ = loop_.error();
          else
            ++frames_;
        }
      }
      std::this_thread::sleep_until(t0 + 40ms);
    }
  }

  VividOutput& loop_;
  const CanSide& can_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mutex_;
  bool enabled_ = true;
  std::string error_;
  std::atomic<std::uint64_t> frames_{0};
};

/// gpio-sim's pull file of line 3 ("teach_button"): pull-up = released (active low).
class Button {
 public:
  bool open(std::string& error) {
    const char* sysfs = std::getenv("DIVSNAV_GPIOSIM_SYSFS");
    if (sysfs == nullptr) {
      error = "DIVSNAV_GPIOSIM_SYSFS not set: not in the kernel-test guest?";
      return false;
    }
    path_ = std::string(sysfs) + "/sim_gpio3/pull";
    return set(true);
  }
  bool set(bool high) const {
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0)
      return false;
    const char* v = high ? "pull-up" : "pull-down";
    const bool ok = ::write(fd, v, std::strlen(v)) > 0;
    ::close(fd);
    return ok;
  }
  /// A short press: 300 ms down (debounce 20 ms, long press 3 s).
  bool shortPress() const {
    if (!set(false))
      return false;
    std::this_thread::sleep_for(300ms);
    return set(true);
  }

 private:
  std::string path_;
};

inline bool hasFault(const nlohmann::json& s, const std::string& kind) {
  if (!s.contains("faults"))
    return false;
  for (const nlohmann::json& f : s["faults"])
    if (f["kind"] == kind)
      return true;
  return false;
}

}  // namespace divsnav::test
