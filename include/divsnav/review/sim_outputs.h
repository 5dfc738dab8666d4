#pragma once

// divs-sim's output folder (DESIGN.md §4): metrics.json, path.csv, estimates.csv and the
// figures, SVG from the review library's SvgPlot (the review report's own plot writer):
// paths from above (Fig. 12), shift per pairing (Fig. 8), the shift-likelihood map (Fig. 5).
// Every file replaces its path atomically (DESIGN.md §6).

#include <string>
#include <vector>

#include "divsnav/sim/closed_loop.h"

namespace divsnav::review {

using sim::EstimateRow;
using sim::ReplayResult;
using sim::RunMetrics;
using sim::TeachResult;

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

/// \brief Fig. 12 as SVG: the teach path (dashed) and replay paths (solid), true poses seen
/// from above, with the odometry belief of the first replay (thin); x horizontal, y vertical
/// (y exaggerated: the axes are not to the same scale).
[[nodiscard]] bool plotPaths(const std::string& path, const TeachResult& teach,
                             const std::vector<PathSeries>& replays, std::string* error);

/// \brief Fig. 8 as SVG: selected shift against the change-image pairing, one line per series
/// (the paper manoeuvre's estimates marked).
[[nodiscard]] bool plotShifts(const std::string& path, const std::vector<EstimateSeries>& series,
                              std::string* error);

/// \brief Fig. 5 as SVG: likelihoodPlot() of the replay's shift vectors against replay
/// distance, with the selected shift.
[[nodiscard]] bool plotLikelihood(const std::string& path, const std::vector<EstimateRow>& rows,
                                  std::string* error);

}  // namespace divsnav::review
