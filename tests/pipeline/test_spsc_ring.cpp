// SpscRing, one thread at a time: empty and full, FIFO order, wraparound, capacity and the
// element count. The two-thread behaviour is in stress_test.cpp.

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "divsnav/pipeline/spsc_ring.h"

namespace divsnav::pipeline {
namespace {

struct Message {
  std::int64_t timestamp_ns = 0;
  std::uint32_t sequence = 0;
  float value = 0.0F;
};

TEST(SpscRing, StartsEmptyAndPopLeavesTheOutputUntouched) {
  // GIVEN a new ring
  SpscRing<Message, 4> ring;
  // WHEN it is popped
  Message out{7, 8, 9.0F};
  // THEN nothing comes out and the output keeps its value
  EXPECT_FALSE(ring.tryPop(out));
  EXPECT_EQ(out.timestamp_ns, 7);
  EXPECT_EQ(out.sequence, 8U);
  EXPECT_TRUE(ring.emptyApprox());
  EXPECT_EQ(ring.sizeApprox(), 0U);
  EXPECT_EQ(ring.capacity(), 4U);
}

TEST(SpscRing, HoldsExactlyCapacityElementsThenRefuses) {
  // GIVEN a ring of 5 slots
  SpscRing<Message, 5> ring;
  // WHEN 5 messages are pushed, THEN all are accepted and counted
  for (std::uint32_t i = 0; i < 5; ++i) {
    ASSERT_TRUE(ring.tryPush({i, i, 0.0F})) << i;
    EXPECT_EQ(ring.sizeApprox(), i + 1U);
  }
  // AND a sixth is refused, changing nothing
  EXPECT_FALSE(ring.tryPush({99, 99, 0.0F}));
  EXPECT_EQ(ring.sizeApprox(), 5U);
  // AND after one pop there is room for exactly one more
  Message out;
  ASSERT_TRUE(ring.tryPop(out));
  EXPECT_EQ(out.sequence, 0U);
  EXPECT_TRUE(ring.tryPush({5, 5, 0.0F}));
  EXPECT_FALSE(ring.tryPush({6, 6, 0.0F}));
  // AND the contents come out in push order, the refused ones absent
  for (std::uint32_t expected = 1; expected <= 5; ++expected) {
    ASSERT_TRUE(ring.tryPop(out));
    EXPECT_EQ(out.sequence, expected);
  }
  EXPECT_FALSE(ring.tryPop(out));
  EXPECT_TRUE(ring.emptyApprox());
}

TEST(SpscRing, WrapsAroundManyTimesKeepingOrder) {
  // GIVEN a ring of 3 slots (not a power of two)
  SpscRing<std::uint64_t, 3> ring;
  std::uint64_t next_in = 0;
  std::uint64_t next_out = 0;
  auto popOne = [&] {
    std::uint64_t out = 0;
    ASSERT_TRUE(ring.tryPop(out));
    // THEN every element comes out once, in order
    EXPECT_EQ(out, next_out);
    ++next_out;
  };
  // WHEN it is topped up and drained by varying amounts, 1000 times round
  for (int round = 0; round < 1000; ++round) {
    const std::uint64_t pushes = 1 + static_cast<std::uint64_t>(round % 3);
    while (next_in - next_out > 3 - pushes) {
      popOne();
    }
    for (std::uint64_t i = 0; i < pushes; ++i) {
      ASSERT_TRUE(ring.tryPush(next_in));
      ++next_in;
    }
    // AND it is full exactly when 3 are queued
    EXPECT_EQ(ring.tryPush(next_in), next_in - next_out < 3);
    if (next_in - next_out < 3) {
      ++next_in;
    }
    for (int i = 0; i < round % 2; ++i) {
      popOne();
    }
    // AND the count is what was pushed and not yet popped
    EXPECT_EQ(ring.sizeApprox(), next_in - next_out);
  }
  EXPECT_GT(next_in, 1000U);  // hundreds of times round the three slots
}

TEST(SpscRing, ACapacityOfOneAlternates) {
  // GIVEN the smallest ring
  SpscRing<int, 1> ring;
  for (int i = 0; i < 10; ++i) {
    // WHEN one element is in, THEN it is full; WHEN it is out, THEN it is empty
    ASSERT_TRUE(ring.tryPush(i));
    EXPECT_FALSE(ring.tryPush(-1));
    EXPECT_EQ(ring.sizeApprox(), 1U);
    int out = -1;
    ASSERT_TRUE(ring.tryPop(out));
    EXPECT_EQ(out, i);
    EXPECT_FALSE(ring.tryPop(out));
  }
}

TEST(SpscRing, KeepsItsIndicesOnSeparateCacheLines) {
  // GIVEN the layout the ring promises: the object spans whole cache lines
  using Ring = SpscRing<Message, 100>;
  EXPECT_EQ(alignof(Ring), kCacheLineBytes);
  EXPECT_EQ(sizeof(Ring) % kCacheLineBytes, 0U);
  // AND a large ring lives on the heap like any aligned object (C++17 aligned new)
  auto heap = std::make_unique<SpscRing<Message, 4096>>();
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(heap.get()) % kCacheLineBytes, 0U);
  EXPECT_TRUE(heap->tryPush({1, 2, 3.0F}));
}

}  // namespace
}  // namespace divsnav::pipeline
