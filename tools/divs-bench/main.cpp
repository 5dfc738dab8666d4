// divs-bench — performance of the DiVS core against the floor no exact method can beat and
// against the published implementation's way (DESIGN.md §5). Google Benchmark; run with
// --benchmark_format=json for machines (--benchmark_filter=REGEX picks benchmarks,
// --benchmark_repetitions=N repeats them). After the runs the ratios the targets name are
// printed on stderr: Update ≤ 1.2 × Floor (both sizes; Floor is the fastest of the floor forms
// measured in the run), every replay step ≤ 1.44 × Floor and ≤ 1.2 × Update.
//
// The replay steps, per control mode (ReplayStepOpenLoop, ReplayStepPaper, ReplayStepContinuous
// and ReplayStepVisual, the last continuous mode with visual correspondence), time what the
// daemon runs per selected frame: nav::ReplayController::onFrame() — stabilisation remap, floor
// profile and its comparison, route decoding, WINC, selection, correspondence, control law, as
// that mode runs them with the default parameters — plus one command() call, on a route
// nav::TeachRecorder recorded (16-bit codes). command() runs at the motor loop's rate, a few
// times per selected frame; ReplayCommand times one call alone. ReplayStep and
// ReplayStepWithFloor time the core estimator alone (core::DriftEstimator, with or without the
// floor), without the nav layer around it.
//
// Frames look like a camera's to a difference pass (camera_frames.h: a dead-leaves scene with
// natural-image statistics, slowly zoomed into, with sensor noise σ = 2) and are never already
// in cache: every benchmark walks a pool of distinct frame buffers twice the size of the
// last-level cache, so each new frame comes from memory, as a camera's DMA'd buffer would.
// Single thread (OpenCV's own threads are switched off). The per-pixel kernels run at the
// SIMD level chosen at run time (core::defaultSimdLevel()); UpdatePortable is the update at
// the portable level, the fallback of a CPU without AVX2 (or an aarch64 robot's NEON).

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "camera_frames.h"
#include "divsnav/core/column_remap.h"
#include "divsnav/core/divs_stream.h"
#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/ground_lateral_estimator.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/core/shift_estimator.h"
#include "divsnav/core/units.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/nav/replay_controller.h"
#include "divsnav/nav/route.h"
#include "divsnav/nav/teach_recorder.h"
#include "floor_pass.h"
#include "parallel_worker.h"

namespace {

using divsnav::core::ImageView;

using divsnav::bench::CameraFrames;

const CameraFrames& pool(int width, int height) {
  static std::map<std::pair<int, int>, std::unique_ptr<CameraFrames>> pools;
  auto& slot = pools[{width, height}];
  if (!slot) {
    slot = std::make_unique<CameraFrames>(width, height);
  }
  return *slot;
}

cv::Mat matOf(const CameraFrames& frames, std::size_t i) {
  return cv::Mat(frames.height(), frames.width(), CV_8UC1, frames.frame(i));
}

void setFrameCounters(benchmark::State& state, int width, int height) {
  state.SetItemsProcessed(state.iterations());
  state.counters["ms_per_frame"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["Mpixel_per_s"] = benchmark::Counter(
      1e-6 * static_cast<double>(state.iterations()) * width * height, benchmark::Counter::kIsRate);
}

// Floor<Form>: one pass of |a − b| into a 256-bin histogram, where a is a new frame from memory
// and b the previous one: exact full-image Otsu must at least read every pixel pair and
// histogram its difference. Each form (floor_pass.cpp) is written as fast as it goes; the
// ratios are taken to the fastest of them in the same run, so that no ratio is flattered.
void floorPass(benchmark::State& state, int width, int height, divsnav::bench::FloorForm form) {
  const CameraFrames& frames = pool(width, height);
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::size_t i = 1;
  std::uint64_t level_sum = 0;
  std::uint64_t small = 0;
  std::uint64_t counted = 0;
  for (auto _ : state) {
    alignas(64) std::uint32_t histogram[256] = {};
    form(frames.frame(i), frames.frame(i - 1), pixels, histogram);
    benchmark::DoNotOptimize(histogram);
    benchmark::ClobberMemory();
    if (counted < 64 * pixels) {  // what the frames' |a − b| is like (outside the timing)
      state.PauseTiming();
      for (int v = 0; v < 256; ++v) {
        level_sum += static_cast<std::uint64_t>(v) * histogram[v];
        small += v <= 4 ? histogram[v] : 0;
        counted += histogram[v];
      }
      state.ResumeTiming();
    }
    i = i + 1 == frames.size() ? 1 : i + 1;
  }
  setFrameCounters(state, width, height);
  if (counted > 0) {
    state.counters["mean_abs_diff"] = static_cast<double>(level_sum) / static_cast<double>(counted);
    state.counters["share_le_4"] = static_cast<double>(small) / static_cast<double>(counted);
  }
}

// Every floor form must give the plain loop's histogram, or it is not a form of the floor.
bool floorFormsAgree(int width, int height) {
  const CameraFrames& frames = pool(width, height);
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::size_t count = 0;
  const divsnav::bench::FloorFormInfo* forms = divsnav::bench::floorForms(count);
  for (std::size_t k = 1; k < 4; ++k) {
    const std::uint8_t* a = frames.frame(k);
    const std::uint8_t* b = frames.frame(k - 1);
    std::uint32_t expected[256] = {};
    for (std::size_t p = 0; p < pixels; ++p) {
      ++expected[a[p] > b[p] ? a[p] - b[p] : b[p] - a[p]];
    }
    for (std::size_t f = 0; f < count; ++f) {
      if (forms[f].form == nullptr) {
        continue;
      }
      std::uint32_t histogram[256] = {};
      forms[f].form(a, b, pixels, histogram);
      if (std::memcmp(histogram, expected, sizeof(expected)) != 0) {
        std::fprintf(stderr, "divs-bench: floor form %s gives another histogram\n", forms[f].name);
        return false;
      }
    }
  }
  return true;
}

// Update: DivsStream::push — difference, Otsu, binary image, change-vector ring update.
// UpdateStabilised: the same of a stabilised frame, DivsStream::push(frame, remap), the frame
// turned about the camera's vertical axis by a yaw that changes every frame (0 … 0.34°, as
// ReplayStepContinuous's odometry wobbles), the map set once a frame as the estimation stage
// sets it. Its excess over Update is the stabilisation's cost.
void update(benchmark::State& state, int width, int height, bool portable, bool stabilised) {
  const CameraFrames& frames = pool(width, height);
  divsnav::core::DivsStream stream;
  if (auto error = stream.configure(divsnav::core::DivsParams{}, width, height)) {
    state.SkipWithError(error->c_str());
    return;
  }
  if (portable) {
    (void)stream.setSimdLevel(divsnav::core::SimdLevel::kPortable);
  }
  state.SetLabel(divsnav::core::toString(stream.simdLevel()));
  divsnav::core::ColumnRemap remap;
  remap.configure(width, height);
  const double focal_px = 0.5 * width / std::tan(0.5 * 60.0 * divsnav::core::kRadPerDeg);
  std::vector<std::vector<int>> maps(7, std::vector<int>(static_cast<std::size_t>(width)));
  for (std::size_t m = 0; m < maps.size(); ++m) {
    const double t = std::tan(0.001 * static_cast<double>(m));
    for (int u = 0; u < width; ++u) {
      const double x = (u + 0.5 - 0.5 * width) / focal_px;
      maps[m][static_cast<std::size_t>(u)] =
          static_cast<int>(std::floor(0.5 * width + focal_px * (x + t) / (1.0 - x * t)));
    }
  }
  const auto push = [&](std::size_t k) {
    if (!stabilised) {
      return stream.push(frames.view(k));
    }
    (void)remap.setMap(maps[k % maps.size()]);
    return stream.push(frames.view(k), remap);
  };
  std::size_t i = 0;
  for (; i < 40; ++i) {
    push(i);
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(push(i));
    i = i + 1 == frames.size() ? 0 : i + 1;
  }
  benchmark::DoNotOptimize(stream.changeVector().data());
  setFrameCounters(state, width, height);
}

// ReplayStep: update + WINC + selection + correspondence + control law, against a 10 m route.
// With the floor (ReplayStepWithFloor) also the ground profile's update and its comparison with
// the teach's ground vector, as continuous mode runs them (core::GroundProfile, beyond the paper),
// its grid sampling the frame box-downscaled by \a ground_downscale (ReplayStepWithFloorDownscale2:
// the option ground_downscale = 2, faster and less accurate; see the README).
void replayStep(benchmark::State& state, int width, int height, bool with_floor,
                int ground_downscale = 1) {
  const CameraFrames& frames = pool(width, height);
  const divsnav::core::DivsParams params;
  divsnav::core::GroundParams ground_params;
  ground_params.downscale = ground_downscale;
  divsnav::core::DriftEstimator estimator;
  divsnav::core::GroundProfile ground;
  divsnav::core::GroundLateralEstimator ground_estimator;
  if (auto error = estimator.configure(params, width, height)) {
    state.SkipWithError(error->c_str());
    return;
  }
  if (auto error = ground.configure(ground_params, params, width, height)) {
    state.SkipWithError(error->c_str());
    return;
  }
  (void)ground_estimator.configure(ground_params.bins, params.correlation_window,
                                   ground.binWidth_m(), ground_params.max_offset_m);
  // A 10 m teach route: one change vector every 1.5 cm, taken from the same kind of frames.
  const std::size_t n = 667;
  std::vector<double> time(n);
  std::vector<double> distance(n);
  std::vector<divsnav::core::ChangeValue> vectors;
  std::vector<divsnav::core::ChangeValue> ground_vectors;
  divsnav::core::DivsStream teach;
  divsnav::core::GroundProfile teach_ground;
  (void)teach.configure(params, width, height);
  (void)teach_ground.configure(ground_params, params, width, height);
  for (std::size_t k = 0; k < n + 25; ++k) {
    const bool ground_ready = teach_ground.push(frames.view(k + 7), 0.0);
    if (teach.push(frames.view(k + 7)) && ground_ready && vectors.size() < n * 50) {
      vectors.insert(vectors.end(), teach.changeVector().begin(), teach.changeVector().end());
      ground_vectors.insert(ground_vectors.end(), teach_ground.vector().begin(),
                            teach_ground.vector().end());
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    time[k] = 0.05 * static_cast<double>(k);
    distance[k] = params.selection_distance_m * static_cast<double>(k);
  }
  const divsnav::core::TeachRoute route{{time, distance, {}}, vectors, params.bins, {}, {}};
  const auto ground_bins = static_cast<std::size_t>(ground_params.bins);
  std::size_t i = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    const divsnav::core::StepPosition position{
        k, 0.05 * static_cast<double>(k), params.selection_distance_m * static_cast<double>(k)};
    if (with_floor) {
      // A small, changing yaw: the grid is re-projected every frame, as in a replay.
      const divsnav::core::DriftResult result = estimator.step(frames.view(i), position, route);
      const bool ready = ground.push(frames.view(i), 0.001 * static_cast<double>(k % 7));
      if (ready && result.valid()) {
        const std::span<const divsnav::core::ChangeValue> teach_ground_vector(
            ground_vectors.data() + result.teach_index * ground_bins, ground_bins);
        benchmark::DoNotOptimize(ground_estimator.estimate(teach_ground_vector, ground.vector()));
      }
      benchmark::DoNotOptimize(result);
    } else {
      benchmark::DoNotOptimize(estimator.step(frames.view(i), position, route));
    }
    i = i + 1 == frames.size() ? 0 : i + 1;
    if (++k == n) {  // end of the route: start a new replay
      k = 0;
      estimator.restart();
      ground.reset();
    }
  }
  setFrameCounters(state, width, height);
}

// GroundGrid: the floor profile's own per-frame work — the grid's projection at a changing yaw,
// its footprint sums and its stream (core::GroundProfile::push()) — at the default SIMD level
// (\a portable: the portable level). Part of every continuous-mode replay step.
void groundGrid(benchmark::State& state, int width, int height, bool portable) {
  const CameraFrames& frames = pool(width, height);
  divsnav::core::GroundProfile ground;
  if (auto error = ground.configure(divsnav::core::GroundParams{}, divsnav::core::DivsParams{},
                                    width, height)) {
    state.SkipWithError(error->c_str());
    return;
  }
  if (portable) {
    (void)ground.setSimdLevel(divsnav::core::SimdLevel::kPortable);
  }
  std::size_t i = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ground.push(frames.view(i), 0.001 * static_cast<double>(k % 7)));
    i = i + 1 == frames.size() ? 0 : i + 1;
    ++k;
  }
  setFrameCounters(state, width, height);
  state.counters["cells"] = static_cast<double>(ground.gridWidth() * ground.gridHeight());
}

// The taught drive: straight along x at 0.3 m/s, one frame a little over q apart, so that every
// frame is selected; the k-th frame is the pool's k-th. \a theta_rad is the odometry heading.
constexpr double kSpeed_mps = 0.3;
constexpr double kFrameSpacing_m = 1.01 * divsnav::core::DivsParams{}.selection_distance_m;

divsnav::msg::Odometry driveOdometry(std::size_t k, double theta_rad) {
  const double distance_m = kFrameSpacing_m * static_cast<double>(k);
  divsnav::msg::Odometry odometry;
  odometry.timestamp_ns = static_cast<std::int64_t>(distance_m / kSpeed_mps * 1e9);
  odometry.distance_m = distance_m;
  odometry.pose = divsnav::msg::Pose2{distance_m, 0.0, theta_rad};
  return odometry;
}

// A route recorded as the daemon records one — nav::TeachRecorder with the default parameters:
// change and ground vectors as 16-bit codes — over the whole frame pool (tens of metres), so that
// a replay of it walks every pool frame once and no frame is in cache. Empty when the recorder
// refuses (the benchmark then reports why start() failed).
const divsnav::nav::Route& taughtRoute(int width, int height) {
  static std::map<std::pair<int, int>, std::unique_ptr<divsnav::nav::Route>> routes;
  auto& slot = routes[{width, height}];
  if (!slot) {
    slot = std::make_unique<divsnav::nav::Route>();
    const CameraFrames& frames = pool(width, height);
    divsnav::nav::TeachRecorder recorder;
    if (auto error = recorder.configure(divsnav::core::DivsParams{}, divsnav::nav::NavParams{},
                                        width, height, frames.size())) {
      std::fprintf(stderr, "divs-bench: teach: %s\n", error->c_str());
      return *slot;
    }
    recorder.start(divsnav::msg::Odometry{});
    for (std::size_t k = 0; k < frames.size(); ++k) {
      (void)recorder.offer(frames.view(k), driveOdometry(k, 0.0),
                           divsnav::msg::Twist{kSpeed_mps, 0.0});
    }
    *slot = recorder.takeRoute();
  }
  return *slot;
}

enum class ReplayMode { kOpenLoop, kPaper, kContinuous, kVisual };

// ReplayStep<Mode>: one selected frame of a replay as the daemon runs it — onFrame() and one
// command() — in a control mode with the default parameters (kVisual: continuous mode with
// visual correspondence). The replay drives the taught drive again: frame k shows what the
// teach saw at k (the shift stays 0, so paper mode never leaves the per-frame path for a
// manoeuvre, which discards frames), its odometry heading wobbling by up to 0.34° so that the
// stabilisation remap and the floor grid's yaw change every frame. At the end of the route a
// new replay starts (w blind frames per lap of thousands). Counters: the fraction of frames
// that gave an estimate and a floor comparison.
void replayMode(benchmark::State& state, int width, int height, ReplayMode mode, bool two_threads) {
  const CameraFrames& frames = pool(width, height);
  const divsnav::nav::Route& route = taughtRoute(width, height);
  divsnav::core::DivsParams divs;
  divsnav::nav::NavParams nav;
  switch (mode) {
    case ReplayMode::kOpenLoop:
      nav.mode = divsnav::nav::ControlMode::kOpenLoop;
      break;
    case ReplayMode::kPaper:
      nav.mode = divsnav::nav::ControlMode::kPaper;
      break;
    case ReplayMode::kContinuous:
      nav.mode = divsnav::nav::ControlMode::kContinuous;
      break;
    case ReplayMode::kVisual:
      nav.mode = divsnav::nav::ControlMode::kContinuous;
      divs.correspondence = divsnav::core::CorrespondenceMode::kVisual;
      break;
  }
  divsnav::nav::ReplayController controller;
  if (auto error = controller.configure(divs, nav, width, height)) {
    state.SkipWithError(error->c_str());
    return;
  }
  if (!controller.start(&route, divsnav::msg::Odometry{})) {
    state.SkipWithError("the taught route cannot be replayed");
    return;
  }
  // Two threads: the floor's piece on the daemon's second estimation thread.
  divsnav::daemon::ParallelWorker worker;
  std::atomic<bool> stop{false};
  std::thread second;
  if (two_threads) {
    second = std::thread([&] { worker.run(stop); });
    controller.setParallelRunner(&worker);
  }
  const auto join = [&] {
    if (second.joinable()) {
      stop.store(true);
      worker.wake();
      second.join();
    }
  };
  const std::size_t lap = frames.size() - 1;  // stops one frame before the route's end
  std::size_t k = 0;
  std::int64_t estimates = 0;
  std::int64_t floor_comparisons = 0;
  for (auto _ : state) {
    const divsnav::msg::Odometry odometry = driveOdometry(k, 0.001 * static_cast<double>(k % 7));
    // Two threads: divsd's capture thread anticipates each frame it hands over on the second
    // estimation thread (its futex wake is the capture thread's, not the frame's); here that
    // call is made before the frame's clock starts, and the frame is timed on its own.
    std::chrono::steady_clock::time_point start;
    if (two_threads) {
      worker.anticipate();
      start = std::chrono::steady_clock::now();
    }
    const auto info = controller.onFrame(frames.view(k), odometry);
    const divsnav::msg::Twist command = controller.command(odometry);
    if (two_threads) {
      state.SetIterationTime(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    estimates += info.estimate ? 1 : 0;
    floor_comparisons += info.ground_valid ? 1 : 0;
    benchmark::DoNotOptimize(info);
    benchmark::DoNotOptimize(command);
    if (++k == lap) {  // end of the route: start a new replay
      k = 0;
      if (!controller.start(&route, divsnav::msg::Odometry{})) {
        state.SkipWithError("the taught route cannot be replayed again");
        join();
        return;
      }
    }
  }
  join();
  setFrameCounters(state, width, height);
  state.counters["estimates"] =
      benchmark::Counter(static_cast<double>(estimates), benchmark::Counter::kAvgIterations);
  state.counters["floor"] = benchmark::Counter(static_cast<double>(floor_comparisons),
                                               benchmark::Counter::kAvgIterations);
  if (two_threads) {
    // The share of floor pieces the second thread had not taken by the time the DiVS piece was
    // done, which the calling thread then ran itself.
    const auto handed = static_cast<double>(worker.piecesRun() + worker.piecesTakenBack());
    state.counters["floor_taken_back"] =
        handed > 0.0 ? static_cast<double>(worker.piecesTakenBack()) / handed : 0.0;
  }
}

// ReplayCommand: one command() of a continuous-mode replay (the motor loop's call, 10 ms of
// driving between calls), with no frame in between.
void replayCommand(benchmark::State& state, int width, int height) {
  const divsnav::nav::Route& route = taughtRoute(width, height);
  divsnav::nav::NavParams nav;
  nav.mode = divsnav::nav::ControlMode::kContinuous;
  divsnav::nav::ReplayController controller;
  if (auto error = controller.configure(divsnav::core::DivsParams{}, nav, width, height)) {
    state.SkipWithError(error->c_str());
    return;
  }
  if (!controller.start(&route, divsnav::msg::Odometry{})) {
    state.SkipWithError("the taught route cannot be replayed");
    return;
  }
  const double step_m = kSpeed_mps * 0.01;
  const auto calls_per_lap = static_cast<std::size_t>(
      kFrameSpacing_m * static_cast<double>(pool(width, height).size() - 1) / step_m);
  std::size_t n = 0;
  for (auto _ : state) {
    divsnav::msg::Odometry odometry;
    odometry.distance_m = step_m * static_cast<double>(n);
    odometry.timestamp_ns = static_cast<std::int64_t>(n) * 10'000'000;
    odometry.pose =
        divsnav::msg::Pose2{odometry.distance_m, 0.0, 0.001 * static_cast<double>(n % 7)};
    benchmark::DoNotOptimize(controller.command(odometry));
    if (++n == calls_per_lap) {
      n = 0;
      if (!controller.start(&route, divsnav::msg::Odometry{})) {
        state.SkipWithError("the taught route cannot be replayed again");
        return;
      }
    }
  }
  state.counters["us_per_call"] =
      benchmark::Counter(1e-6 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Winc: one WINC shift vector (eq. 9) at the default d and e, a teach vector whose windows
// are normalised already (the visual search's cache) against the frame's replay vector: the
// cost of each candidate of a visual search, and of the one comparison of the other modes.
// The vectors are two of the benchmark's camera frames' change vectors, 8 frames apart.
// WincScreen: the float screen of the same pair (its peak alone), which the visual search runs
// on every candidate before the exact shift vector of the few that may be best.
void winc(benchmark::State& state, bool screen) {
  const divsnav::core::DivsParams params;
  divsnav::core::ShiftEstimator estimator;
  if (auto error = estimator.configure(params.bins, params.correlation_window)) {
    state.SkipWithError(error->c_str());
    return;
  }
  const CameraFrames& frames = pool(640, 480);
  const auto changeVector = [&](std::size_t first) {
    divsnav::core::DivsStream stream;
    (void)stream.configure(params, 640, 480);
    for (std::size_t k = first; k <= first + static_cast<std::size_t>(params.window_frames); ++k) {
      (void)stream.push(frames.view(k));
    }
    return std::vector<divsnav::core::ChangeValue>(stream.changeVector().begin(),
                                                   stream.changeVector().end());
  };
  const std::vector<divsnav::core::ChangeValue> teach = changeVector(0);
  const std::vector<divsnav::core::ChangeValue> replay = changeVector(8);
  estimator.configureTeachCache(1);
  estimator.cacheTeach(0, teach);
  estimator.setReplay(replay);
  std::vector<double> shift_vector(static_cast<std::size_t>(estimator.shiftVectorSize()));
  for (auto _ : state) {
    if (screen) {
      benchmark::DoNotOptimize(estimator.screenAgainstCachedTeach(0));
    } else {
      estimator.estimateAgainstCachedTeach(0, shift_vector);
      benchmark::DoNotOptimize(shift_vector.data());
      benchmark::ClobberMemory();
    }
  }
  state.counters["ns_per_vector"] =
      benchmark::Counter(1e-9 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// FromScratch: the published implementation's way — every frame, the w differences of the last
// w + 1 frames are recomputed, each Otsu-thresholded, averaged into the change image, and the
// change vector summed from it (OpenCV, as Cight does it).
void fromScratch(benchmark::State& state, int width, int height) {
  const CameraFrames& frames = pool(width, height);
  const divsnav::core::DivsParams params;
  const int w = params.window_frames;
  const int d = params.bins;
  cv::Mat difference;
  cv::Mat binary;
  cv::Mat change(height, width, CV_32F);
  std::vector<float> vector(static_cast<std::size_t>(d));
  std::size_t i = static_cast<std::size_t>(w) + 1;
  for (auto _ : state) {
    change.setTo(0);
    for (int l = 0; l < w; ++l) {
      const std::size_t k = i - static_cast<std::size_t>(w) + static_cast<std::size_t>(l);
      cv::absdiff(matOf(frames, k - 1), matOf(frames, k), difference);
      cv::threshold(difference, binary, 0, 1, cv::THRESH_BINARY | cv::THRESH_OTSU);
      cv::accumulate(binary, change);
    }
    change *= 1.0 / w;
    const cv::Mat upper = change.rowRange(0, height / 2);
    for (int j = 0; j < d; ++j) {
      vector[static_cast<std::size_t>(j)] =
          static_cast<float>(cv::sum(upper.colRange(j * width / d, (j + 1) * width / d))[0]);
    }
    benchmark::DoNotOptimize(vector.data());
    i = i + 1 == frames.size() ? static_cast<std::size_t>(w) + 1 : i + 1;
  }
  setFrameCounters(state, width, height);
}

// OpenCvRunningSum: a plain OpenCV running sum — one difference, Otsu, add the new binary image
// and subtract the one leaving the window (kept in a ring), then the change vector.
void openCvRunningSum(benchmark::State& state, int width, int height) {
  const CameraFrames& frames = pool(width, height);
  const divsnav::core::DivsParams params;
  const int w = params.window_frames;
  const int d = params.bins;
  std::vector<cv::Mat> ring(static_cast<std::size_t>(w));
  for (auto& b : ring) {
    b = cv::Mat::zeros(height, width, CV_8UC1);
  }
  cv::Mat difference;
  cv::Mat sum = cv::Mat::zeros(height, width, CV_16S);
  std::vector<float> vector(static_cast<std::size_t>(d));
  std::size_t i = 1;
  std::size_t head = 0;
  for (auto _ : state) {
    cv::absdiff(matOf(frames, i - 1), matOf(frames, i), difference);
    cv::subtract(sum, ring[head], sum, cv::noArray(), CV_16S);
    cv::threshold(difference, ring[head], 0, 1, cv::THRESH_BINARY | cv::THRESH_OTSU);
    cv::add(sum, ring[head], sum, cv::noArray(), CV_16S);
    head = (head + 1) % ring.size();
    const cv::Mat upper = sum.rowRange(0, height / 2);
    for (int j = 0; j < d; ++j) {
      vector[static_cast<std::size_t>(j)] =
          static_cast<float>(cv::sum(upper.colRange(j * width / d, (j + 1) * width / d))[0] / w);
    }
    benchmark::DoNotOptimize(vector.data());
    i = i + 1 == frames.size() ? 1 : i + 1;
  }
  setFrameCounters(state, width, height);
}

// Forwards everything to the reporter the user chose and remembers each run's time per
// iteration so that the ratios can be printed at the end.
class RatioReporter : public benchmark::BenchmarkReporter {
 public:
  explicit RatioReporter(std::unique_ptr<benchmark::BenchmarkReporter> inner)
      : inner_(std::move(inner)) {}
  bool ReportContext(const Context& context) override { return inner_->ReportContext(context); }
  void ReportRuns(const std::vector<Run>& runs) override {
    // With --benchmark_repetitions the median aggregate stands for the benchmark; without,
    // its single run does. CPU time, not wall time: every benchmark is one thread, and on a
    // shared machine wall time also counts the time another process held the core.
    for (const Run& run : runs) {
      if (run.error_occurred) {
        continue;
      }
      const std::string name = run.run_name.str();
      // Wall-clock time for the benchmarks that use more than one thread.
      const double seconds = name.find("TwoThreads") != std::string::npos
                                 ? run.GetAdjustedRealTime()
                                 : run.GetAdjustedCPUTime();
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name == "median") {
        seconds_[name] = seconds;
        medians_.insert(name);
      } else if (run.run_type == Run::RT_Iteration && medians_.count(name) == 0) {
        seconds_[name] = seconds;
      }
    }
    inner_->ReportRuns(runs);
  }
  void Finalize() override {
    inner_->Finalize();
    for (const char* tag : {"/640x480", "/320x240"}) {
      const auto [form, t] = fastestFloor(tag);
      if (t > 0) {
        std::fprintf(stderr, "floor%s: fastest form %s, %.4f ms per frame\n", tag, form.c_str(),
                     1e-6 * t);  // GetAdjustedCPUTime() is in the runs' unit, ns
      }
    }
    ratio("Update/640x480", "Floor/640x480", 1.2);
    ratio("Update/320x240", "Floor/320x240", 1.2);
    ratio("UpdatePortable/640x480", "Floor/640x480", 0.0);
    // Issue 14: every replay step within 1.2 × 1.2 = 1.44 × the floor, on one core's CPU time.
    // DESIGN.md §5: the whole replay step of every mode, as the daemon runs it, within 1.2 ×
    // the update. divsd runs the modes without the floor (open loop, paper) on one thread, as
    // timed here; the modes with it (continuous, visual) on two, the floor's piece on its
    // second estimation thread: their target is the two-thread steps' wall time below, and
    // their one-core time is printed as the work it is. Issue 13: the core estimator with the
    // floor (ReplayStepWithFloor) within 1.2 × the update on one core.
    for (const char* step :
         {"ReplayStep/640x480", "ReplayStepWithFloor/640x480", "ReplayStepOpenLoop/640x480",
          "ReplayStepPaper/640x480", "ReplayStepContinuous/640x480", "ReplayStepVisual/640x480"}) {
      ratio(step, "Floor/640x480", 1.44);
    }
    for (const char* step : {"ReplayStep/640x480", "ReplayStepWithFloor/640x480",
                             "ReplayStepOpenLoop/640x480", "ReplayStepPaper/640x480"}) {
      ratio(step, "Update/640x480", 1.2);
    }
    ratio("ReplayStepContinuous/640x480", "Update/640x480", 0.0);
    ratio("ReplayStepVisual/640x480", "Update/640x480", 0.0);
    // As divsd runs the floor's modes on two cores: wall clock per frame, the floor's piece
    // beside the image's.
    for (const char* step :
         {"ReplayStepContinuousTwoThreads/640x480", "ReplayStepVisualTwoThreads/640x480"}) {
      ratio(step, "Floor/640x480", 1.44);
      ratio(step, "Update/640x480", 1.2);
    }
    ratio("GroundGrid/640x480", "Update/640x480", 0.0);
    // The floor on the frame downscaled by 2 (ground_downscale = 2): informative, the option
    // costs accuracy (README).
    ratio("ReplayStepWithFloorDownscale2/640x480", "Update/640x480", 0.0);
    ratio("FromScratch/640x480", "Update/640x480", 0.0);
    ratio("OpenCvRunningSum/640x480", "Update/640x480", 0.0);
    ratio("FromScratch/640x480", "ReplayStepVisual/640x480", 0.0);
  }

 private:
  // The fastest floor form measured at \a tag ("/640x480"): its name and seconds per frame.
  std::pair<std::string, double> fastestFloor(const std::string& tag) const {
    std::pair<std::string, double> best{"", -1.0};
    for (const auto& [name, t] : seconds_) {
      const std::size_t at = name.find(tag);
      if (name.rfind("Floor", 0) == 0 && at != std::string::npos &&
          (best.second < 0 || t < best.second)) {
        best = {name.substr(5, at - 5), t};
      }
    }
    return best;
  }
  double find(const std::string& prefix) const {
    if (prefix.rfind("Floor/", 0) == 0) {
      return fastestFloor(prefix.substr(5)).second;
    }
    for (const auto& [name, t] : seconds_) {
      if (name.rfind(prefix, 0) == 0) {
        return t;
      }
    }
    return -1.0;
  }
  void ratio(const std::string& a, const std::string& b, double target) const {
    const double ta = find(a);
    const double tb = find(b);
    if (ta <= 0 || tb <= 0) {
      return;
    }
    if (target > 0) {
      std::fprintf(stderr, "ratio %s / %s = %.3f (target <= %.2f: %s)\n", a.c_str(), b.c_str(),
                   ta / tb, target, ta / tb <= target ? "met" : "MISSED");
    } else {
      std::fprintf(stderr, "ratio %s / %s = %.3f\n", a.c_str(), b.c_str(), ta / tb);
    }
  }

  std::unique_ptr<benchmark::BenchmarkReporter> inner_;
  std::map<std::string, double> seconds_;
  std::set<std::string> medians_;
};

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  std::string format = "console";
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg.rfind("--benchmark_format=", 0) == 0) {
      format = arg.substr(std::strlen("--benchmark_format="));
      if (format != "json" && format != "console") {
        std::fprintf(stderr, "divs-bench: --benchmark_format must be json or console\n");
        return 2;
      }
    }
  }
  struct Size {
    int width;
    int height;
  };
  for (const Size s : {Size{640, 480}, Size{320, 240}}) {
    // Built by appending: GCC 12 at -O3 warns (-Wrestrict, a false positive) on a chain of
    // std::string operator+ starting from a literal.
    std::string tag = "/";
    tag += std::to_string(s.width);
    tag += 'x';
    tag += std::to_string(s.height);
    const auto add = [&](const char* name, auto function, auto... args) {
      std::string full = name;
      full += tag;
      return benchmark::RegisterBenchmark(full.c_str(), function, s.width, s.height, args...);
    };
    if (!floorFormsAgree(s.width, s.height)) {
      return 1;
    }
    std::size_t forms = 0;
    const divsnav::bench::FloorFormInfo* form = divsnav::bench::floorForms(forms);
    for (std::size_t f = 0; f < forms; ++f) {
      if (form[f].form != nullptr) {
        std::string name = "Floor";
        name += form[f].name;
        add(name.c_str(), floorPass, form[f].form);
      }
    }
    add("Update", update, false, false);
    add("UpdatePortable", update, true, false);
    add("UpdateStabilised", update, false, true);
    add("GroundGrid", groundGrid, false);
    add("GroundGridPortable", groundGrid, true);
    add("ReplayStep", replayStep, false, 1);
    add("ReplayStepWithFloor", replayStep, true, 1);
    add("ReplayStepWithFloorDownscale2", replayStep, true, 2);
    add("ReplayStepOpenLoop", replayMode, ReplayMode::kOpenLoop, false);
    add("ReplayStepPaper", replayMode, ReplayMode::kPaper, false);
    add("ReplayStepContinuous", replayMode, ReplayMode::kContinuous, false);
    add("ReplayStepVisual", replayMode, ReplayMode::kVisual, false);
    // Wall-clock time of each frame (its CPU time would count one thread of two).
    add("ReplayStepContinuousTwoThreads", replayMode, ReplayMode::kContinuous, true)
        ->UseManualTime();
    add("ReplayStepVisualTwoThreads", replayMode, ReplayMode::kVisual, true)->UseManualTime();
    add("ReplayCommand", replayCommand);
    add("OpenCvRunningSum", openCvRunningSum);
    add("FromScratch", fromScratch);
  }
  {
    std::string size = "/";
    size += std::to_string(divsnav::core::DivsParams{}.bins);
    size += 'x';
    size += std::to_string(divsnav::core::DivsParams{}.correlation_window);
    benchmark::RegisterBenchmark(("Winc" + size).c_str(), winc, false);
    benchmark::RegisterBenchmark(("WincScreen" + size).c_str(), winc, true);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 2;
  }
  std::unique_ptr<benchmark::BenchmarkReporter> inner;
  if (format == "json") {
    inner = std::make_unique<benchmark::JSONReporter>();
  } else {
    inner = std::make_unique<benchmark::ConsoleReporter>();
  }
  RatioReporter reporter(std::move(inner));
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
