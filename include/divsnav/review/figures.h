#pragma once

// The figures the review report and divs-sim's output folder share, built on SvgPlot: the
// shift-likelihood map (the paper's Fig. 5) and the series colours.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "divsnav/review/flight_log_data.h"
#include "divsnav/review/svg_plot.h"

namespace divsnav::review {

/// \brief The colour of the \a i-th series of a figure (a fixed palette, cycled).
[[nodiscard]] std::string seriesColor(std::size_t i);

/// \brief Fig. 5: the shift likelihood S(s) over (replay distance, shift s): each shift vector
/// normalised to 0..1 (its minimum black, its maximum white; non-finite values black), placed
/// at its distance_m in at most 1200 distance bins (a bin: the mean of its vectors; an empty
/// bin repeats the one before it), with the selected shift (\a selected_distance_m,
/// \a selected_shift) drawn over it in red. Vectors without values or with a non-finite
/// distance are left out. \return nullopt when no vector remains. Not real-time safe.
[[nodiscard]] std::optional<SvgPlot> likelihoodPlot(const std::string& title,
                                                    const std::vector<ShiftSample>& vectors,
                                                    std::vector<double> selected_distance_m,
                                                    std::vector<double> selected_shift);

}  // namespace divsnav::review
