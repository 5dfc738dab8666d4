// The thread hand-offs are on the real-time path: after construction, tryPush, tryPop, write
// and read allocate nothing. This executable links the counting operator new (tests/support).

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "allocation_counter.h"
#include "divsnav/pipeline/latest_slot.h"
#include "divsnav/pipeline/spsc_ring.h"

namespace divsnav::pipeline {
namespace {

struct Message {
  std::int64_t timestamp_ns = 0;
  double value = 0.0;
};

TEST(PipelineAllocations, TheCounterSeesAllocations) {
  // GIVEN the counting allocator, an allocation is seen (so a zero below means something)
  const auto before = test::threadAllocations();
  auto p = std::make_unique<int>(3);
  EXPECT_GE(test::threadAllocations() - before, 1U);
}

TEST(PipelineAllocations, RingAndSlotAllocateNothingAfterConstruction) {
  // GIVEN a ring and a slot, constructed
  auto ring = std::make_unique<SpscRing<Message, 64>>();
  auto slot = std::make_unique<LatestSlot<Message>>();
  // WHEN they are used: filled past full, drained past empty, written and read many times
  const auto before = test::threadAllocations();
  std::uint64_t pushed = 0;
  std::uint64_t popped = 0;
  std::uint64_t versions = 0;
  for (int round = 0; round < 100; ++round) {
    for (int i = 0; i < 80; ++i) {
      pushed += ring->tryPush({i, 1.0}) ? 1 : 0;
    }
    Message out;
    while (ring->tryPop(out)) {
      ++popped;
    }
    for (int i = 0; i < 10; ++i) {
      slot->write({i, 2.0});
    }
    versions += slot->read(out);
    versions += ring->sizeApprox();
  }
  // THEN nothing was allocated
  EXPECT_EQ(test::threadAllocations() - before, 0U);
  EXPECT_EQ(pushed, 6400U);
  EXPECT_EQ(popped, pushed);
  EXPECT_GT(versions, 0U);
}

}  // namespace
}  // namespace divsnav::pipeline
