#pragma once

#include <cstddef>
#include <cstdint>

namespace divsnav::bench {

/// \brief One form of the floor: the histogram of |a[i] − b[i]| over \a pixels pixels, added to
/// \a histogram (256 bins). Every form computes exactly the same histogram.
using FloorForm = void (*)(const std::uint8_t* a, const std::uint8_t* b, std::size_t pixels,
                           std::uint32_t* histogram);

struct FloorFormInfo {
  const char* name;  ///< benchmark name suffix, e.g. "Fused4"
  FloorForm form;    ///< nullptr when this CPU cannot run it
};

/// \brief Every form tried, in a fixed order (those this CPU cannot run have form == nullptr).
/// \param[out] count number of entries.
const FloorFormInfo* floorForms(std::size_t& count);

}  // namespace divsnav::bench
