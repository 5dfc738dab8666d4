#pragma once

// The review report: one self-contained HTML page (inline CSS, inline SVG figures, inline
// base64 JPEG and PNG images; no network reference) built from a loaded flight log. Figures
// by element id: fig-paths, fig-shift, fig-likelihood, fig-thumbnails (per replay N the table
// fig-thumbnails-N: replay and teach frames, replay and teach change images at 8 pairings),
// fig-commands, fig-timeline; the summary table is id "summary" (per replay N, cells
// replay-N-final-lateral-error-m etc. carry the value in metres/degrees in data-value;
// replay-N-route, replay-N-teach name its route and the teach it was paired with).

#include <filesystem>
#include <optional>
#include <string>

#include "divsnav/review/flight_log_data.h"

namespace divsnav::review {

/// \brief The report page for \a data: the figures that have data, a "no data" note in the
/// others. Not real-time safe (allocates); reentrant.
[[nodiscard]] std::string renderReportHtml(const FlightLogData& data);

}  // namespace divsnav::review
