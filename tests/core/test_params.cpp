#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <set>
#include <string>
#include <type_traits>

#include "divsnav/core/params.h"

namespace divsnav::core {
namespace {

TEST(DivsParams, DefaultsAreThePapers) {
  // GIVEN the default parameter set
  const DivsParams p;
  // THEN it carries the values of the paper (w = 25, d = 50, e = 5, q = 1.5 cm, ±10°, ±0.5 m)
  EXPECT_EQ(p.window_frames, 25);
  EXPECT_EQ(p.bins, 50);
  EXPECT_EQ(p.correlation_window, 5);
  EXPECT_DOUBLE_EQ(p.selection_distance_m, 0.015);
  EXPECT_DOUBLE_EQ(p.heading_gain_deg_per_column, 1.0);
  EXPECT_DOUBLE_EQ(p.heading_limit_deg, 10.0);
  EXPECT_DOUBLE_EQ(p.lateral_gain_m_per_column, 0.01);
  EXPECT_DOUBLE_EQ(p.lateral_limit_m, 0.5);
  EXPECT_EQ(p.otsu_region, OtsuRegion::kFull);
  EXPECT_EQ(p.selection, ShiftSelection::kHillClimb);
  EXPECT_EQ(p.correspondence, CorrespondenceMode::kDistance);
  EXPECT_FALSE(validate(p).has_value());
}

struct BadCase {
  const char* name;
  void (*mutate)(DivsParams&);
  const char* mentions;
};

class DivsParamsRejects : public testing::TestWithParam<BadCase> {};

TEST_P(DivsParamsRejects, ImpossibleValueWithAClearMessage) {
  // GIVEN defaults with one impossible value
  DivsParams p;
  GetParam().mutate(p);
  // WHEN validated
  const auto error = validate(p);
  // THEN it is rejected by a message naming the parameter
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find(GetParam().mentions), std::string::npos) << *error;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, DivsParamsRejects,
    testing::Values(
        BadCase{"w0", [](DivsParams& p) { p.window_frames = 0; }, "divs.w"},
        BadCase{"wHuge", [](DivsParams& p) { p.window_frames = 256; }, "divs.w"},
        BadCase{"eEqualsD", [](DivsParams& p) { p.correlation_window = 50; }, "divs.e"},
        BadCase{"eAboveD",
                [](DivsParams& p) {
                  p.bins = 10;
                  p.correlation_window = 12;
                },
                "divs.e"},
        BadCase{"e1", [](DivsParams& p) { p.correlation_window = 1; }, "divs.e"},
        BadCase{"d1", [](DivsParams& p) { p.bins = 1; }, "divs.d"},
        BadCase{"q0", [](DivsParams& p) { p.selection_distance_m = 0.0; }, "divs.q"},
        BadCase{"qNeg", [](DivsParams& p) { p.selection_distance_m = -1.0; }, "divs.q"},
        BadCase{"qNaN", [](DivsParams& p) { p.selection_distance_m = std::nan(""); }, "divs.q"},
        BadCase{"downscale0", [](DivsParams& p) { p.downscale = 0; }, "divs.downscale"},
        BadCase{"limit0", [](DivsParams& p) { p.heading_limit_deg = 0.0; }, "divs.heading_limit"},
        BadCase{"gainNeg", [](DivsParams& p) { p.lateral_gain_m_per_column = -0.01; },
                "divs.lateral_gain"}),
    [](const testing::TestParamInfo<BadCase>& param_info) {
      return std::string(param_info.param.name);
    });

TEST(DivsParams, ImageMustHoldTheBins) {
  // GIVEN d = 50 bins
  const DivsParams p;
  // THEN a 49-column image is rejected, a 50-column one accepted, and downscale counts
  EXPECT_TRUE(validateForImage(p, 49, 10).has_value());
  EXPECT_FALSE(validateForImage(p, 50, 10).has_value());
  DivsParams scaled = p;
  scaled.downscale = 2;
  EXPECT_TRUE(validateForImage(scaled, 99, 10).has_value());
  EXPECT_TRUE(validateForImage(p, 640, 1).has_value());
  EXPECT_TRUE(validateForImage(p, 0, 0).has_value());
}

TEST(DivsParams, EnumSpellingsRoundTrip) {
  for (auto v : {OtsuRegion::kFull, OtsuRegion::kUpper}) {
    OtsuRegion back{};
    ASSERT_TRUE(fromString(toString(v), back));
    EXPECT_EQ(back, v);
  }
  for (auto v : {ShiftSelection::kHillClimb, ShiftSelection::kArgmax}) {
    ShiftSelection back{};
    ASSERT_TRUE(fromString(toString(v), back));
    EXPECT_EQ(back, v);
  }
  for (auto v :
       {CorrespondenceMode::kDistance, CorrespondenceMode::kTime, CorrespondenceMode::kIndex}) {
    CorrespondenceMode back{};
    ASSERT_TRUE(fromString(toString(v), back));
    EXPECT_EQ(back, v);
  }
  OtsuRegion region{};
  EXPECT_FALSE(fromString("lower", region));
  EXPECT_EQ(toString(ShiftSelection::kHillClimb), "hill_climb");
}

TEST(DivsParams, EveryParameterIsListedOnceWithUnitAndRange) {
  // GIVEN the parameter list
  DivsParams p;
  int numeric = 0;
  int enums = 0;
  std::set<std::string> names;
  forEachParam(p, [&](const ParamInfo& info, auto& value) {
    using Value = std::decay_t<decltype(value)>;
    names.insert(std::string(info.name));
    // THEN each descriptor's kind is its field's type
    EXPECT_EQ(info.kind, paramKindOf<Value>()) << info.name;
    EXPECT_FALSE(info.description.empty()) << info.name;
    if constexpr (std::is_enum_v<Value>) {
      ++enums;
      // AND an enumeration's spellings are its toString()/fromString() ones, by value
      ASSERT_FALSE(info.spellings.empty()) << info.name;
      for (std::size_t i = 0; i < info.spellings.size(); ++i) {
        const auto v = static_cast<Value>(i);
        EXPECT_EQ(toString(v), info.spellings[i]) << info.name;
        Value back{};
        EXPECT_TRUE(fromString(info.spellings[i], back)) << info.name;
        EXPECT_EQ(back, v) << info.name;
      }
    } else {
      ++numeric;
      EXPECT_FALSE(info.unit.empty()) << info.name;
      EXPECT_LT(info.min, info.max) << info.name;
      EXPECT_TRUE(info.spellings.empty()) << info.name;
    }
  });
  // AND 10 numeric and 3 enumerated parameters are listed, each name once
  EXPECT_EQ(numeric, 10);
  EXPECT_EQ(enums, 3);
  EXPECT_EQ(names.size(), 13U);
}

}  // namespace
}  // namespace divsnav::core
