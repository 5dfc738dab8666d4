// LatestSlot, one thread at a time: nothing before the first write, the latest value and its
// version afterwards. The two-thread behaviour is in stress_test.cpp.

#include <gtest/gtest.h>

#include <cstdint>

#include "divsnav/pipeline/latest_slot.h"

namespace divsnav::pipeline {
namespace {

struct Estimate {
  std::int64_t timestamp_ns = 0;
  double shift_columns = 0.0;
  double confidence = 0.0;
};

TEST(LatestSlot, IsEmptyUntilTheFirstWrite) {
  // GIVEN a new slot
  LatestSlot<Estimate> slot;
  // WHEN it is read, THEN version 0 says nothing was written and the output is untouched
  Estimate out{5, 6.0, 7.0};
  EXPECT_EQ(slot.read(out), 0U);
  EXPECT_EQ(out.timestamp_ns, 5);
  EXPECT_EQ(out.shift_columns, 6.0);
}

TEST(LatestSlot, ReadGivesTheLatestValueAndItsVersion) {
  // GIVEN one write
  LatestSlot<Estimate> slot;
  EXPECT_EQ(slot.write({100, 1.0, 0.5}), 1U);
  Estimate out;
  // WHEN it is read, THEN the value comes with version 1
  EXPECT_EQ(slot.read(out), 1U);
  EXPECT_EQ(out.timestamp_ns, 100);
  // AND reading again gives the same value and version (an old value is recognisable)
  out = {};
  EXPECT_EQ(slot.read(out), 1U);
  EXPECT_EQ(out.timestamp_ns, 100);
  // WHEN three more are written before a read, THEN only the last one is seen
  EXPECT_EQ(slot.write({200, 2.0, 0.5}), 2U);
  EXPECT_EQ(slot.write({300, 3.0, 0.5}), 3U);
  EXPECT_EQ(slot.write({400, 4.0, 0.5}), 4U);
  EXPECT_EQ(slot.read(out), 4U);
  EXPECT_EQ(out.timestamp_ns, 400);
  EXPECT_EQ(out.shift_columns, 4.0);
}

TEST(LatestSlot, AlternatingWritesAndReadsSeeEveryValue) {
  // GIVEN a writer and a reader taking turns, many times round the three buffers, with an
  // extra write that nobody reads every other turn
  LatestSlot<Estimate> slot;
  std::uint64_t version = 0;
  for (std::int64_t i = 1; i <= 50; ++i) {
    if (i % 2 == 0) {
      EXPECT_EQ(slot.write({-i, 0.0, 0.0}), ++version);
    }
    EXPECT_EQ(slot.write({i, static_cast<double>(i), 0.0}), ++version);
    // WHEN the reader reads
    Estimate out;
    // THEN it sees the write just made, never the overwritten one
    ASSERT_EQ(slot.read(out), version);
    EXPECT_EQ(out.timestamp_ns, i);
  }
}

}  // namespace
}  // namespace divsnav::pipeline
