#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "divsnav/core/floor_to_int.h"

namespace divsnav::core {
namespace {

TEST(FloorToInt, EqualsStdFloorAcrossZeroAndAtIntegers) {
  // Integers, the doubles either side of them, and values across zero, where truncation and
  // floor differ.
  for (int i = -1000; i <= 1000; ++i) {
    const double x = i;
    for (const double v : {x, std::nextafter(x, -1e9), std::nextafter(x, 1e9), x + 0.5, x - 0.25}) {
      ASSERT_EQ(floorToInt(v), static_cast<int>(std::floor(v))) << v;
    }
  }
  EXPECT_EQ(floorToInt(-0.0), 0);
  EXPECT_EQ(floorToInt(-1e-300), -1);
  EXPECT_EQ(floorToInt(std::numeric_limits<int>::max() - 0.5), std::numeric_limits<int>::max() - 1);
  EXPECT_EQ(floorToInt(static_cast<double>(std::numeric_limits<int>::min())),
            std::numeric_limits<int>::min());
  static_assert(floorToInt(-2.5) == -3 && floorToInt(2.5) == 2);
}

}  // namespace
}  // namespace divsnav::core
