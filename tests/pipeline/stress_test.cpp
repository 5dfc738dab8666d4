// SpscRing and LatestSlot with a real writer thread and a real reader thread, millions of
// items: the ring delivers every item once, in order (sequence and checksum); the slot never
// hands out a torn value and its versions never go back. Built twice (tests/pipeline): as is,
// and with -fsanitize=thread so that ThreadSanitizer checks the memory ordering.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>
#include <thread>

#include "divsnav/pipeline/latest_slot.h"
#include "divsnav/pipeline/spsc_ring.h"

#ifndef DIVSNAV_STRESS_ITEMS
#define DIVSNAV_STRESS_ITEMS 10'000'000
#endif

namespace divsnav::pipeline {
namespace {

constexpr std::uint64_t kItems = DIVSNAV_STRESS_ITEMS;

/// SplitMix64: every field of a message is derived from its sequence number.
constexpr std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

struct Item {
  std::uint64_t sequence = 0;
  std::uint64_t payload = 0;  ///< mix(sequence)
};

TEST(SpscRingStress, TwoThreadsPassEveryItemOnceInOrder) {
  // GIVEN a small ring (so it is full and empty often) between a writer and a reader thread
  auto ring = std::make_unique<SpscRing<Item, 256>>();
  std::uint64_t sent_checksum = 0;
  std::uint64_t full = 0;
  // WHEN the writer pushes kItems numbered items, retrying while full
  std::thread writer([&] {
    for (std::uint64_t i = 0; i < kItems; ++i) {
      const Item item{i, mix(i)};
      while (!ring->tryPush(item)) {
        ++full;
        std::this_thread::yield();
      }
      sent_checksum += item.payload;
    }
  });
  // AND the reader pops until it has them all
  std::uint64_t received = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t corrupt = 0;
  std::uint64_t received_checksum = 0;
  Item item;
  while (received < kItems) {
    if (!ring->tryPop(item)) {
      std::this_thread::yield();
      continue;
    }
    out_of_order += item.sequence != received ? 1 : 0;
    corrupt += item.payload != mix(item.sequence) ? 1 : 0;
    received_checksum += item.payload;
    ++received;
  }
  writer.join();
  // THEN every item arrived once, in order, intact, and the ring is empty
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_EQ(corrupt, 0U);
  EXPECT_EQ(received_checksum, sent_checksum);
  EXPECT_FALSE(ring->tryPop(item));
  EXPECT_TRUE(ring->emptyApprox());
  RecordProperty("full_retries", static_cast<int>(full > 1'000'000'000 ? 1'000'000'000 : full));
}

/// A value big enough to tear (two cache lines): every word is derived from one counter.
struct Wide {
  std::array<std::uint64_t, 16> words{};
};

Wide wideOf(std::uint64_t n) {
  Wide w;
  for (std::size_t i = 0; i < w.words.size(); ++i) {
    w.words[i] = mix(n + i);
  }
  w.words[0] = n;
  return w;
}

bool consistent(const Wide& w) {
  for (std::size_t i = 1; i < w.words.size(); ++i) {
    if (w.words[i] != mix(w.words[0] + i)) {
      return false;
    }
  }
  return true;
}

TEST(LatestSlotStress, AReaderNeverSeesATornValueOrAnOlderVersion) {
  // GIVEN a slot between a writer thread and a reader thread
  auto slot = std::make_unique<LatestSlot<Wide>>();
  const std::uint64_t writes = kItems / 4;
  // WHEN the writer publishes `writes` values as fast as it can, value n with version n
  std::thread writer([&] {
    for (std::uint64_t n = 1; n <= writes; ++n) {
      if (slot->write(wideOf(n)) != n) {
        ADD_FAILURE() << "write " << n << " was not given version " << n;
        return;
      }
    }
  });
  // AND the reader reads until it has seen the last one
  std::uint64_t last_version = 0;
  std::uint64_t reads = 0;
  std::uint64_t distinct = 0;
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  std::uint64_t mislabelled = 0;
  Wide value;
  while (last_version < writes) {
    const std::uint64_t version = slot->read(value);
    ++reads;
    if (version == 0) {
      std::this_thread::yield();
      continue;
    }
    // THEN the value is whole, it is the one its version names, and versions never go back
    torn += consistent(value) ? 0 : 1;
    mislabelled += value.words[0] != version ? 1 : 0;
    backwards += version < last_version ? 1 : 0;
    distinct += version != last_version ? 1 : 0;
    last_version = version;
    if ((reads & 0xff) == 0) {
      std::this_thread::yield();  // let the writer run on a loaded 2-core machine
    }
  }
  writer.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(mislabelled, 0U);
  EXPECT_EQ(backwards, 0U);
  EXPECT_EQ(last_version, writes);
  EXPECT_GT(distinct, 1U) << "the reader should see more than the last value";
}

}  // namespace
}  // namespace divsnav::pipeline
