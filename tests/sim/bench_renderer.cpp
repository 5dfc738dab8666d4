// Render time per preset at 640x480, single-threaded. Built by default, run by hand:
//   build/tests/sim/divs-sim-bench-render

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "divsnav/sim/renderer.h"

namespace divsnav::sim {
namespace {

void renderPreset(benchmark::State& state, WorldPreset preset, bool conditions,
                  double pitch_deg = 0.0) {
  WorldConfig wc;
  wc.preset = preset;
  wc.route = {{0, 0, 0}, {10, 0, 0}};
  std::string error;
  auto world = World::generate(wc, &error);
  if (!world) {
    state.SkipWithError(error.c_str());
    return;
  }
  Conditions cond;
  if (conditions) {
    cond.noise_sigma = 2;
    cond.moving_objects = 8;
    cond.auto_exposure_step = 0.1;
    cond.light_direction_deg = 40;
  }
  CameraModel camera;
  camera.pitch_deg = pitch_deg;  // a pitched camera casts walls in a level canvas
  Renderer r;
  if (!r.configure(*world, camera, cond, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  std::vector<std::uint8_t> img(640 * 480);
  int k = 0;
  for (auto _ : state) {
    const double x = 0.01 * (k % 1000);
    const bool ok = r.render({x, 0.0, 0.0}, 0.04 * k, img);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(img.data());
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}

void generatePreset(benchmark::State& state, WorldPreset preset) {
  WorldConfig wc;
  wc.preset = preset;
  wc.route = {{0, 0, 0}, {10, 0, 0}};
  for (auto _ : state) {
    std::string error;
    auto world = World::generate(wc, &error);
    benchmark::DoNotOptimize(world);
  }
}

BENCHMARK_CAPTURE(renderPreset, corridor, WorldPreset::kCorridor, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(renderPreset, entrance, WorldPreset::kEntrance, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(renderPreset, parking, WorldPreset::kParking, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(renderPreset, parking_conditions, WorldPreset::kParking, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(renderPreset, corridor_pitch10, WorldPreset::kCorridor, false, 10.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(renderPreset, parking_pitch10, WorldPreset::kParking, false, 10.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(generatePreset, corridor, WorldPreset::kCorridor)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(generatePreset, parking, WorldPreset::kParking)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace divsnav::sim
