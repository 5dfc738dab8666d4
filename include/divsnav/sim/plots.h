#pragma once

#include <string>
#include <vector>

#include "divsnav/sim/closed_loop.h"

namespace divsnav::sim {

/// \brief A labelled series of drift estimates (one line of a Fig. 8 plot).
struct EstimateSeries {
  std::string label;
  const std::vector<EstimateRow>* rows = nullptr;
};

/// \brief A labelled replay drawn over its teach (one solid line of a Fig. 12 plot).
struct PathSeries {
  std::string label;
  const ReplayResult* replay = nullptr;
};

/// \brief Writes metrics.json: the DESIGN.md §4 keys plus the along-track and position errors.
/// \param[out] error one line on failure. Not real-time safe (file I/O), as all of this header.
[[nodiscard]] bool writeMetricsJson(const std::string& path, const RunMetrics& metrics,
                                    const std::string& scenario, const std::string& mode,
                                    std::string* error);

/// \brief Writes path.csv, one row per control tick of the replay: t, teach pose, true pose,
/// odometry pose, estimate (shift, Δθ, Δy, confidence), command, state, errors.
[[nodiscard]] bool writePathCsv(const std::string& path, const ReplayResult& replay,
                                std::string* error);

/// \brief Writes estimates.csv: one row per drift estimate (the shift vectors are left out).
[[nodiscard]] bool writeEstimatesCsv(const std::string& path,
                                     const std::vector<EstimateRow>& estimates, std::string* error);

/// \brief Fig. 12: the teach path (dashed) and replay paths (solid), seen from above, with the
/// odometry belief of the first replay (thin); x horizontal, y vertical (exaggerated scale).
[[nodiscard]] bool plotPaths(const std::string& path, const TeachResult& teach,
                             const std::vector<PathSeries>& replays, std::string* error);

/// \brief Fig. 8: selected shift against the pairing index, one line per series.
[[nodiscard]] bool plotShifts(const std::string& path, const std::vector<EstimateSeries>& series,
                              std::string* error);

/// \brief Fig. 5: the shift likelihood map over time (column = estimate, row = shift s, gray =
/// S normalised per column) with the selected shift drawn over it.
[[nodiscard]] bool plotLikelihood(const std::string& path, const std::vector<EstimateRow>& rows,
                                  std::string* error);

}  // namespace divsnav::sim
