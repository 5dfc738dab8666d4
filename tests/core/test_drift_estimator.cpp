#include <gtest/gtest.h>

#include <algorithm>
#include <span>
#include <vector>

#include "divsnav/core/drift_estimator.h"
#include "synthetic_corridor.h"

namespace divsnav::core {
namespace {

ImageView viewOf(const cv::Mat& image) {
  return ImageView{image.data, image.cols, image.rows, static_cast<std::ptrdiff_t>(image.step)};
}

constexpr int kWidth = 320;
constexpr int kHeight = 160;
constexpr double kStep = 0.015;

// A teach route recorded every 1.5 cm along a corridor.
struct Recorded {
  std::vector<double> time;
  std::vector<double> distance;
  std::vector<ChangeValue> vectors;
  TeachRoute route(int bins) const {
    return TeachRoute{{time, distance, {}}, vectors, bins, {}, {}};
  }
};

Recorded teachRun(const DivsParams& p, const eval::CorridorScene& scene, int frames) {
  Recorded r;
  DivsStream stream;
  EXPECT_FALSE(stream.configure(p, kWidth, kHeight).has_value());
  for (int k = 0; k < frames; ++k) {
    if (stream.push(viewOf(scene.render(kStep * k, 0.0, 0.0, kWidth, kHeight)))) {
      r.time.push_back(0.05 * k);
      r.distance.push_back(kStep * k);
      r.vectors.insert(r.vectors.end(), stream.changeVector().begin(), stream.changeVector().end());
    }
  }
  return r;
}

// Replays the corridor starting \a offset_frames ahead of the teach start while odometry claims
// it started at the teach start; returns (replay vector index, teach index) pairs.
std::vector<int> shifts;  // of the last replayRun()

std::vector<std::pair<std::size_t, std::size_t>> replayRun(const DivsParams& p,
                                                           const eval::CorridorScene& scene,
                                                           const TeachRoute& route,
                                                           int offset_frames, int frames) {
  DriftEstimator estimator;
  EXPECT_FALSE(estimator.configure(p, kWidth, kHeight).has_value());
  std::vector<std::pair<std::size_t, std::size_t>> matches;
  shifts.clear();
  std::size_t vectors = 0;
  for (int k = 0; k < frames; ++k) {
    const cv::Mat frame = scene.render(kStep * (k + offset_frames), 0.0, 0.0, kWidth, kHeight);
    const double odometry_m = kStep * k;  // wrong by offset_frames × 1.5 cm
    const auto w = static_cast<std::size_t>(p.window_frames);
    const std::size_t index =
        static_cast<std::size_t>(k) >= w ? static_cast<std::size_t>(k) - w : 0;
    const DriftResult r = estimator.step(viewOf(frame), {index, 0.05 * k, odometry_m}, route);
    if (r.valid()) {
      matches.emplace_back(vectors++, r.teach_index);
      shifts.push_back(r.shift.shift_columns);
    }
  }
  return matches;
}

TEST(DriftEstimator, VisualCorrespondenceFindsThePlaceOdometryGetsWrong) {
  // GIVEN a teach route and a replay that starts 8 frames (12 cm) further along, with odometry
  // that does not know it
  const eval::CorridorScene scene(31);
  DivsParams p;
  p.window_frames = 10;
  const Recorded teach = teachRun(p, scene, 80);
  const TeachRoute route = teach.route(p.bins);
  // WHEN paired by distance THEN every replay vector k is paired with teach vector k (wrong)
  p.correspondence = CorrespondenceMode::kDistance;
  for (const auto& [k, teach_index] : replayRun(p, scene, route, 8, 50)) {
    EXPECT_EQ(teach_index, k);
  }
  // WHEN paired visually THEN replay vector k is paired with teach vector k + 8 (the truth)
  p.correspondence = CorrespondenceMode::kVisual;
  p.visual_window_vectors = 12;
  const auto matches = replayRun(p, scene, route, 8, 50);
  ASSERT_GT(matches.size(), 30U);
  for (const auto& [k, teach_index] : matches) {
    EXPECT_EQ(teach_index, k + 8) << "replay vector " << k;
  }
  // AND correctly paired, a straight replay of a straight teach shows no shift
  for (const int s : shifts) {
    EXPECT_EQ(s, 0);
  }
}

TEST(DriftEstimator, VisualCorrespondenceNeverMovesBackwards) {
  // GIVEN a replay that goes past the end of the taught route
  const eval::CorridorScene scene(32);
  DivsParams p;
  p.window_frames = 10;
  p.correspondence = CorrespondenceMode::kVisual;
  const Recorded teach = teachRun(p, scene, 40);
  const auto matches = replayRun(p, scene, teach.route(p.bins), 0, 60);
  // THEN the matches are non-decreasing and end on the last teach vector
  for (std::size_t i = 1; i < matches.size(); ++i) {
    EXPECT_GE(matches[i].second, matches[i - 1].second);
  }
  EXPECT_EQ(matches.back().second, teach.time.size() - 1);
}

TEST(DriftEstimator, TheVisualSearchNeverUsesAnotherRoutesTeachVectors) {
  // GIVEN two routes taught in different corridors, and a visual replay that steps against the
  // first and then, without a restart, against the second
  const eval::CorridorScene first_scene(31);
  const eval::CorridorScene second_scene(35);
  DivsParams p;
  p.window_frames = 10;
  const Recorded first = teachRun(p, first_scene, 60);
  const Recorded second = teachRun(p, second_scene, 60);
  p.correspondence = CorrespondenceMode::kVisual;
  DriftEstimator estimator;
  ASSERT_FALSE(estimator.configure(p, kWidth, kHeight).has_value());
  ShiftEstimator reference;
  ASSERT_FALSE(reference.configure(p.bins, p.correlation_window).has_value());
  std::vector<double> expected(static_cast<std::size_t>(reference.shiftVectorSize()));
  int checked = 0;
  for (int k = 0; k < 50; ++k) {
    const Recorded& taught = k < 25 ? first : second;
    const TeachRoute route = taught.route(p.bins);
    const cv::Mat frame = second_scene.render(kStep * k, 0.0, 0.0, kWidth, kHeight);
    const DriftResult r = estimator.step(viewOf(frame), {0, 0.05 * k, kStep * k}, route);
    if (!r.valid() || k < 25) {
      continue;
    }
    // THEN each shift vector is the one of the chosen teach vector of the route stepped
    // against, computed afresh (the first route's cached windows would give another)
    const std::span<const ChangeValue> teach_vector(
        taught.vectors.data() + r.teach_index * static_cast<std::size_t>(p.bins),
        static_cast<std::size_t>(p.bins));
    reference.estimate(teach_vector, estimator.stream().changeVector(), expected);
    ASSERT_EQ(estimator.shiftVector().size(), expected.size());
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), estimator.shiftVector().begin()))
        << "frame " << k;
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

TEST(DriftEstimator, TheScreenedVisualSearchChoosesWhatAnExactSearchOfEveryCandidateChooses) {
  // GIVEN a route whose every teach vector comes three times at one place: twice exactly (the
  // exact peaks tie: the first must win) and once with one bin 1e-6 larger (the exact peaks
  // differ far below the float screen's resolution: the exact comparison must decide)
  const eval::CorridorScene scene(33);
  DivsParams p;
  p.window_frames = 10;
  const Recorded teach = teachRun(p, scene, 70);
  const auto d = static_cast<std::size_t>(p.bins);
  Recorded tripled;
  for (std::size_t i = 0; i < teach.time.size(); ++i) {
    for (int copy = 0; copy < 3; ++copy) {
      tripled.time.push_back(teach.time[i]);
      tripled.distance.push_back(teach.distance[i]);
      const auto first = teach.vectors.begin() + static_cast<std::ptrdiff_t>(i * d);
      tripled.vectors.insert(tripled.vectors.end(), first, first + static_cast<std::ptrdiff_t>(d));
      if (copy == 2) {
        tripled.vectors[tripled.vectors.size() - d + 7] *= 1.0F + 1e-6F;
      }
    }
  }
  const TeachRoute route = tripled.route(p.bins);
  p.correspondence = CorrespondenceMode::kVisual;
  DriftEstimator estimator;
  ASSERT_FALSE(estimator.configure(p, kWidth, kHeight).has_value());
  ShiftEstimator reference;
  ASSERT_FALSE(reference.configure(p.bins, p.correlation_window).has_value());
  Correspondence expected_position(CorrespondenceMode::kDistance);
  std::vector<double> shift(static_cast<std::size_t>(reference.shiftVectorSize()));
  std::size_t last_match = 0;
  int ties = 0;
  int near_ties = 0;
  int checked = 0;
  for (int k = 0; k < 60; ++k) {
    // WHEN replayed along the taught corridor, a little to one side
    const cv::Mat frame = scene.render(kStep * k, 0.02, 0.01, kWidth, kHeight);
    const StepPosition position{0, 0.05 * k, kStep * k};
    const std::size_t expected = expected_position.match(route.track, position);
    const DriftResult r = estimator.step(viewOf(frame), position, route);
    if (!r.valid()) {
      continue;
    }
    // THEN the chosen teach vector is the first of the search window with the largest exact
    // peak, every candidate computed exactly
    const auto window = static_cast<std::size_t>(p.visual_window_vectors);
    const std::size_t first =
        std::min(std::max(last_match, expected > window ? expected - window : 0), route.size() - 1);
    const std::size_t last = std::min(route.size() - 1, std::max(first, expected + window));
    std::size_t best = first;
    double best_peak = 0.0;
    std::vector<double> peaks;
    for (std::size_t i = first; i <= last; ++i) {
      reference.estimate(std::span<const ChangeValue>(tripled.vectors.data() + i * d, d),
                         estimator.stream().changeVector(), shift);
      const double peak = *std::max_element(shift.begin(), shift.end());
      peaks.push_back(peak);
      if (i == first || peak > best_peak) {
        best_peak = peak;
        best = i;
      }
    }
    ASSERT_EQ(r.teach_index, best) << "frame " << k;
    last_match = best;
    ++checked;
    std::sort(peaks.begin(), peaks.end());
    const double second = peaks.size() > 1 ? peaks[peaks.size() - 2] : -1.0;
    ties += second == best_peak ? 1 : 0;
    near_ties += second != best_peak && best_peak - second < 1e-4 ? 1 : 0;
  }
  EXPECT_GT(checked, 30);
  // AND both kinds of contest were decided (a tie between the exact copies of the best and, when
  // the perturbed copy is best, a near-tie with them)
  EXPECT_GT(ties, 0);
  EXPECT_GT(near_ties, 0);
}

}  // namespace
}  // namespace divsnav::core
