#pragma once

#include <cstdint>
#include <span>

#include "divsnav/core/divs_stream.h"

namespace divsnav::core {

/// \brief Compact storage of change vectors: 16-bit codes and one scale per vector.
///
/// Why: a stored route must stay within 256 bytes per selected frame (DESIGN §5) while it
/// carries both the change vector and the ground vector; as floats they would need 392 bytes.
/// Change values are non-negative sums, and every use of them (WINC's Pearson correlation) is
/// invariant to a common scale, so scale = max / 65535 and code = round(v / scale) lose at most
/// half a code, 1 part in 131 070 of the largest value.
///
/// \return the scale; v_j ≈ codes_j · scale. A vector of zeros (or NaN/negative values, which
/// a DivsStream never produces) encodes as zeros with scale 0. \a codes.size() must equal
/// \a vector.size(). Real-time safe.
float encodeChangeVector(std::span<const ChangeValue> vector, std::span<std::uint16_t> codes);

/// \brief Inverse of encodeChangeVector(): out_j = codes_j · scale. Sizes must match.
void decodeChangeVector(std::span<const std::uint16_t> codes, float scale,
                        std::span<ChangeValue> out);

}  // namespace divsnav::core
