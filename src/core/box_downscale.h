#pragma once

#include <cstdint>

#include "divsnav/core/image_view.h"

namespace divsnav::core {

/// \brief Rows first_row … out_height − 1 of \a frame box-downscaled by \a factor (≥ 2) into
/// \a out (out_width pixels a row, row y at out + y · out_width): each pixel the mean of its
/// factor × factor frame pixels, rounded half up (integers: exact). \a frame must hold at least
/// out_height · factor rows of out_width · factor pixels. Vectorised at factor 2; no
/// allocation, no I/O (internal: DivsStream's and GroundProfile's downscale).
void boxDownscale(const ImageView& frame, int factor, int first_row, int out_width, int out_height,
                  std::uint8_t* out);

}  // namespace divsnav::core
