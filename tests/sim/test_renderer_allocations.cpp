// Renderer::render() must not allocate: it runs in the simulated camera's read() path.
// This executable replaces the global operator new to count allocations.

#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "divsnav/sim/renderer.h"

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
  const auto before = divsnav::test::allocations();
  bool ok = true;
  for (int k = 0; k < 50; ++k) {
    ok = r.render({0.2 * k, 0.01 * k, 0.002 * k}, 0.04 * k, img) && ok;
  }
  const auto after = divsnav::test::allocations();
  // THEN nothing was allocated
  EXPECT_TRUE(ok);
  EXPECT_EQ(after - before, 0U);
}

}  // namespace
}  // namespace divsnav::sim
