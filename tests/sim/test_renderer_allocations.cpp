// Renderer::render() must not allocate: it runs in the simulated camera's read() path.
// This executable replaces the global operator new to count allocations.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "divsnav/sim/renderer.h"

namespace {
std::atomic<long> g_allocations{0};

// Out of line so that GCC does not pair an inlined new with free() and warn about a
// mismatched allocation (-Wmismatched-new-delete, seen in the sanitizer build).
[[gnu::noinline]] void* acquire(std::size_t n) {
  return std::malloc(n == 0 ? 1 : n);
}
[[gnu::noinline]] void release(void* p) noexcept {
  std::free(p);
}
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = acquire(n)) {
    return p;
  }
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void operator delete(void* p) noexcept {
  release(p);
}
void operator delete[](void* p) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  release(p);
}

namespace divsnav::sim {
namespace {

TEST(RendererAllocations, RenderAllocatesNothing) {
  // GIVEN a configured parking renderer with every condition switched on
  WorldConfig wc;
  wc.preset = WorldPreset::kParking;
  wc.route = {{0, 0, 0}, {10, 0, 0}};
  std::string error;
  auto world = World::generate(wc, &error);
  ASSERT_TRUE(world) << error;
  Conditions cond;
  cond.noise_sigma = 2;
  cond.moving_objects = 10;
  cond.auto_exposure_step = 0.2;
  cond.removed_objects_fraction = 0.2;
  cond.light_direction_deg = 30;
  Renderer r;
  ASSERT_TRUE(r.configure(*world, {}, cond, &error)) << error;
  std::vector<std::uint8_t> img(640 * 480);
  // WHEN rendering 50 frames along the route
  const long before = g_allocations.load();
  bool ok = true;
  for (int k = 0; k < 50; ++k) {
    ok = r.render({0.2 * k, 0.01 * k, 0.002 * k}, 0.04 * k, img) && ok;
  }
  const long after = g_allocations.load();
  // THEN nothing was allocated
  EXPECT_TRUE(ok);
  EXPECT_EQ(after - before, 0);
}

}  // namespace
}  // namespace divsnav::sim
