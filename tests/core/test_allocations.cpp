// The real-time path must not allocate: after warm-up, a replay step (stream update, WINC,
// selection, correspondence, control law) performs zero heap allocations. This executable
// replaces the global operator new to count them.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/frame_selector.h"
#include "synthetic_corridor.h"

// The replacements below pair malloc with free by design; GCC cannot see that once they are
// inlined into callers and warns about new/free pairs.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) {
    return p;
  }
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return operator new(size, align);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace divsnav::core {
namespace {

TEST(Allocations, TheCounterSeesAllocations) {
  // GIVEN the counting allocator, an allocation is seen (so a zero below means something)
  const long before = g_allocations.load();
  auto* v = new std::vector<int>(100);
  EXPECT_GE(g_allocations.load() - before, 2);
  delete v;
}

TEST(Allocations, ReplayStepAllocatesNothingAfterWarmUp) {
  // GIVEN a configured estimator, a teach route and pre-rendered frames
  const int width = 320;
  const int height = 240;
  DivsParams p;
  for (const auto mode : {ShiftSelection::kHillClimb, ShiftSelection::kArgmax}) {
    for (const auto correspondence : {CorrespondenceMode::kDistance, CorrespondenceMode::kTime,
                                      CorrespondenceMode::kIndex, CorrespondenceMode::kVisual}) {
      p.selection = mode;
      p.correspondence = correspondence;
      DriftEstimator estimator;
      ASSERT_FALSE(estimator.configure(p, width, height).has_value());
      const eval::CorridorScene scene(9);
      std::vector<cv::Mat> frames;
      for (int k = 0; k < 60; ++k) {
        frames.push_back(scene.render(0.015 * k, 0.01, 0.0, width, height));
      }
      const std::size_t n = 200;
      std::vector<double> time(n);
      std::vector<double> distance(n);
      std::vector<ChangeValue> vectors(n * static_cast<std::size_t>(p.bins));
      for (std::size_t i = 0; i < n; ++i) {
        time[i] = 0.05 * static_cast<double>(i);
        distance[i] = 0.015 * static_cast<double>(i);
        for (int j = 0; j < p.bins; ++j) {
          vectors[i * static_cast<std::size_t>(p.bins) + static_cast<std::size_t>(j)] =
              static_cast<float>((i * 7 + static_cast<std::size_t>(j) * 3) % 11);
        }
      }
      const TeachRoute route{TeachTrack{time, distance}, vectors, p.bins};
      FrameSelector selector(p.selection_distance_m);
      auto run = [&](int first, int count) {
        int valid = 0;
        for (int k = first; k < first + count; ++k) {
          const auto& frame = frames[static_cast<std::size_t>(k)];
          const double d = 0.015 * k;
          if (!selector.offer(d)) {
            continue;
          }
          const ImageView view{frame.data, frame.cols, frame.rows,
                               static_cast<std::ptrdiff_t>(frame.step)};
          const DriftResult r =
              estimator.step(view, StepPosition{static_cast<std::size_t>(k), 0.05 * k, d}, route);
          valid += r.valid ? 1 : 0;
        }
        return valid;
      };
      run(0, 30);  // warm-up: the stream fills
      // WHEN steps run after warm-up, including a time zero
      const long before = g_allocations.load();
      const int valid = run(30, 20);
      estimator.timeZero();
      run(50, 10);
      const long allocations = g_allocations.load() - before;
      // THEN estimates were produced and not one allocation happened
      EXPECT_GT(valid, 0);
      EXPECT_EQ(allocations, 0) << toString(mode) << "/" << toString(correspondence);
    }
  }
}

}  // namespace
}  // namespace divsnav::core
