#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "divsnav/pipeline/spsc_byte_ring.h"

namespace divsnav::pipeline {
namespace {

std::span<const std::byte> bytesOf(const std::string& s) {
  return std::as_bytes(std::span(s.data(), s.size()));
}

TEST(SpscByteRing, RecordsComeOutInOrderAcrossTheWrapAndAFullRingRefuses) {
  // GIVEN a 256-byte ring
  SpscByteRing ring(256);
  EXPECT_EQ(ring.maxRecordBytes(), 124u);
  EXPECT_TRUE(ring.tryReserve(125).empty());
  // WHEN records of varying sizes go through it, many times its capacity, each read back
  for (int k = 0; k < 200; ++k) {
    const std::string record(static_cast<std::size_t>(k % 37), static_cast<char>('a' + k % 26));
    ASSERT_TRUE(ring.tryPush(bytesOf(record))) << k;
    std::span<const std::byte> out;
    ASSERT_TRUE(ring.peek(out)) << k;
    // THEN each comes out whole (the wrap never splits one)
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(out.data()), out.size()), record) << k;
    ring.pop();
  }
  std::span<const std::byte> none;
  EXPECT_FALSE(ring.peek(none));
  // AND a ring holding what it can refuses the next record, and takes it once read
  const std::string big(100, 'x');
  ASSERT_TRUE(ring.tryPush(bytesOf(big)));
  ASSERT_TRUE(ring.tryPush(bytesOf(big)));
  EXPECT_FALSE(ring.tryPush(bytesOf(big)));
  ASSERT_TRUE(ring.peek(none));
  ring.pop();
  EXPECT_TRUE(ring.tryPush(bytesOf(big)));
}

TEST(SpscByteRing, AWriterAndAReaderThreadSeeEveryRecordIntact) {
  // GIVEN a small ring, a writer thread pushing numbered records of varying length
  SpscByteRing ring(1024);
  constexpr std::uint32_t kRecords = 200'000;
  std::thread writer([&] {
    std::vector<std::uint32_t> words(40);
    for (std::uint32_t k = 0; k < kRecords;) {
      const std::size_t n = 1 + k % 40;
      for (std::size_t i = 0; i < n; ++i) {
        words[i] = k + static_cast<std::uint32_t>(i);
      }
      if (ring.tryPush(std::as_bytes(std::span(words.data(), n)))) {
        ++k;
      }
    }
  });
  // WHEN a reader drains it
  std::uint32_t expected = 0;
  bool intact = true;
  while (expected < kRecords) {
    std::span<const std::byte> out;
    if (!ring.peek(out)) {
      continue;
    }
    const std::size_t n = out.size() / 4;
    intact = intact && n == 1 + expected % 40;
    for (std::size_t i = 0; i < n && intact; ++i) {
      std::uint32_t w = 0;
      std::memcpy(&w, out.data() + 4 * i, 4);
      intact = w == expected + i;
    }
    ring.pop();
    ++expected;
  }
  writer.join();
  // THEN every record came in order and whole
  EXPECT_TRUE(intact);
}

}  // namespace
}  // namespace divsnav::pipeline
