#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "divsnav/core/ground_profile.h"
#include "divsnav/core/params.h"
#include "divsnav/daemon/crc32c.h"
#include "divsnav/daemon/route_file.h"
#include "route_test_util.h"

namespace divsnav::daemon {
namespace {

using test::makeMeta;
using test::makeRoute;
using test::routeParams;

// Offsets of the version-1 header (the format's specification, route_file.cpp).
constexpr std::size_t kVersionAt = 8;
constexpr std::size_t kHeaderSizeAt = 12;
constexpr std::size_t kFlagsAt = 16;
constexpr std::size_t kFramesAt = 20;
constexpr std::size_t kVectorsAt = 24;
constexpr std::size_t kBinsAt = 28;
constexpr std::size_t kCreatedAt = 40;
constexpr std::size_t kLengthAt = 48;
constexpr std::size_t kFxAt = 72;

void putLe(std::vector<std::uint8_t>& image, std::size_t at, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) {
    image[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }
}

std::uint32_t getU32(const std::vector<std::uint8_t>& image, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) {
    v |= static_cast<std::uint32_t>(image[at + static_cast<std::size_t>(i)]) << (8 * i);
  }
  return v;
}

/// The decoder's error for \a image ("" when it accepts it).
std::string refusal(const std::vector<std::uint8_t>& image) {
  std::string error;
  if (decodeRoute(image, &error)) {
    return "";
  }
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  return error;
}

/// \a image with its CRCs recomputed after an edit.
std::vector<std::uint8_t> resealed(std::vector<std::uint8_t> image) {
  resealRouteImage(image);
  return image;
}

/// Whether \a image stores a parameter named \a name.
bool storesParam(const std::vector<std::uint8_t>& image, std::string_view name) {
  std::string needle(1, static_cast<char>(name.size()));
  needle += name;
  return std::search(image.begin(), image.end(), needle.begin(), needle.end()) != image.end();
}

/// Offset of the value of stored parameter \a name (after its name and kind bytes).
std::size_t paramValueAt(const std::vector<std::uint8_t>& image, std::string_view name) {
  std::string needle(1, static_cast<char>(name.size()));
  needle += name;
  const auto it = std::search(image.begin(), image.end(), needle.begin(), needle.end());
  EXPECT_NE(it, image.end()) << name;
  return static_cast<std::size_t>(it - image.begin()) + needle.size() + 1;
}

TEST(Crc32c, MatchesTheStandardCheckValue) {
  const std::string_view text = "123456789";
  const auto bytes = std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  EXPECT_EQ(crc32c(bytes), 0xE3069283U);
  // Continuing a checksum over the rest gives the checksum of the whole.
  EXPECT_EQ(crc32c(bytes.subspan(4), crc32c(bytes.first(4))), 0xE3069283U);
}

TEST(RouteFile, RoundTripIsBitIdentical) {
  // GIVEN a route of 300 frames (5 blocks) with d = 50, g = 32, marked incomplete
  const nav::Route route = makeRoute(300, 11);
  const RouteMeta meta = makeMeta(routeParams(), 1'797'544'200'123'456'789, false);
  ASSERT_EQ(routeEncodeError(route, meta), std::nullopt);
  // WHEN it is encoded and decoded
  const std::vector<std::uint8_t> image = encodeRoute(route, meta);
  std::string error;
  const auto loaded = decodeRoute(image, &error);
  ASSERT_TRUE(loaded) << error;
  // THEN meta, parameters and every frame are the same, and encoding again gives the same bytes
  EXPECT_EQ(loaded->meta.created_unix_ns, meta.created_unix_ns);
  EXPECT_FALSE(loaded->meta.complete);
  EXPECT_EQ(loaded->meta.camera_width_px, 640);
  EXPECT_EQ(loaded->meta.camera_height_px, 480);
  EXPECT_EQ(loaded->meta.camera_hfov_deg, meta.camera_hfov_deg);
  EXPECT_EQ(loaded->route.params().width, 640);
  EXPECT_EQ(loaded->route.params().height, 480);
  EXPECT_TRUE(loaded->route.params().ground == route.params().ground);
  EXPECT_EQ(loaded->route.vectorCount(), route.vectorCount());
  EXPECT_EQ(loaded->route.length_m(), route.length_m());
  EXPECT_TRUE(test::samePrefix(route, loaded->route, route.profileSize()));
  std::vector<core::ChangeValue> a(50), b(50);
  for (std::size_t i = 0; i < route.vectorCount(); ++i) {
    route.vector(i, a);
    loaded->route.vector(i, b);
    ASSERT_EQ(a, b) << i;
  }
  EXPECT_EQ(encodeRoute(loaded->route, loaded->meta), image);
}

TEST(RouteFile, NoGroundVectorsRoundTrip) {
  const nav::RouteParams params = routeParams(50, 0);
  const nav::Route route = makeRoute(70, 2, params);
  const std::vector<std::uint8_t> image = encodeRoute(route, makeMeta(params));
  std::string error;
  const auto loaded = decodeRoute(image, &error);
  ASSERT_TRUE(loaded) << error;
  EXPECT_EQ(loaded->route.groundBins(), 0);
  EXPECT_TRUE(test::samePrefix(route, loaded->route, 70));
}

TEST(RouteFile, StaysWithin256BytesPerSelectedFrame) {
  // GIVEN a 10 m route at the paper's d = 50 and the default g = 32 (667 frames)
  const nav::Route route = makeRoute(667, 3);
  // WHEN written THEN the whole file, header included, is at most 256 bytes per frame
  const std::vector<std::uint8_t> image = encodeRoute(route, makeMeta());
  EXPECT_LE(image.size(), 256u * route.profileSize());
  EXPECT_EQ(routeRecordBytes(50, 32), 225u);
  // AND even a short 2 m route fits
  const nav::Route short_route = makeRoute(134, 3);
  EXPECT_LE(encodeRoute(short_route, makeMeta()).size(), 256u * short_route.profileSize());
}

/// Calls \a visit(info, field) for the \a k-th stored parameter of \a params (DiVS then floor).
template <typename Visitor>
bool visitParam(nav::RouteParams& params, int k, Visitor&& visit) {
  int i = 0;
  bool found = false;
  const auto one = [&](const core::ParamInfo& info, auto& field) {
    if (i++ == k) {
      found = true;
      visit(info, field);
    }
  };
  core::forEachParam(params.divs, one);
  core::forEachGroundParam(params.ground, one);
  return found;
}

TEST(RouteFile, StoresEveryDivsAndFloorParameter) {
  // GIVEN, for each parameter the descriptors list, a route taught with that parameter alone
  // set to a valid value other than its default
  int count = 0;
  for (int k = 0;; ++k, ++count) {
    nav::RouteParams probe = routeParams();
    if (!visitParam(probe, k, [](const core::ParamInfo&, auto&) {})) {
      break;
    }
    bool stored = false;
    std::string name;
    // Candidates: the default ± 1 (or ± a tenth for reals), the bounds, other enumerators.
    for (int candidate = 0; candidate < 6 && !stored; ++candidate) {
      nav::RouteParams params = routeParams();
      bool changed = false;
      visitParam(params, k, [&](const core::ParamInfo& info, auto& field) {
        using T = std::decay_t<decltype(field)>;
        name = std::string(info.name);
        T before = field;
        if constexpr (std::is_enum_v<T>) {
          const auto n = static_cast<int>(info.spellings.size());
          field = static_cast<T>((static_cast<int>(field) + 1 + candidate) % n);
        } else if constexpr (std::is_same_v<T, bool>) {
          field = !field;
        } else {
          const double step = std::is_same_v<T, int> ? 1.0 : 0.1 * std::abs(double(field)) + 0.01;
          const double values[] = {double(field) + step, double(field) - step, info.min, info.max,
                                   double(field) + 2 * step};
          if (candidate >= 5) {
            return;
          }
          field = static_cast<T>(values[candidate]);
        }
        changed = !(field == before);
      });
      if (!changed) {
        continue;
      }
      nav::Route route;
      test::fillRoute(route, 5, params, 1);
      const RouteMeta meta = makeMeta(params);
      if (params.divs.bins > nav::kMaxRecordBins ||
          params.ground.bins > nav::kMaxRecordGroundBins || routeEncodeError(route, meta)) {
        continue;  // not a value a route can be taught with; try the next one
      }
      // WHEN it is written and read back
      std::string error;
      const auto loaded = decodeRoute(encodeRoute(route, meta), &error);
      ASSERT_TRUE(loaded) << error;
      // THEN the parameter has the changed value, not the default
      nav::RouteParams read = loaded->route.params();
      bool same = false;
      visitParam(params, k, [&](const core::ParamInfo&, auto& want) {
        visitParam(read, k, [&](const core::ParamInfo&, auto& got) {
          if constexpr (std::is_same_v<std::decay_t<decltype(want)>, std::decay_t<decltype(got)>>) {
            same = want == got;
          }
        });
      });
      EXPECT_TRUE(same) << "parameter " << name << " is not stored in the route file";
      stored = true;
    }
    EXPECT_TRUE(stored) << "found no valid non-default value for parameter " << name;
  }
  int expected = 0;
  nav::RouteParams all;
  core::forEachParam(all.divs, [&](const core::ParamInfo&, auto&) { ++expected; });
  core::forEachGroundParam(all.ground, [&](const core::ParamInfo&, auto&) { ++expected; });
  EXPECT_EQ(count, expected);
  EXPECT_GE(count, 21);
}

TEST(RouteFile, EveryCorruptByteIsRefused) {
  // GIVEN a route of 150 frames of d = 8, g = 6 (3 blocks)
  nav::RouteParams params = routeParams(8, 6);
  const nav::Route route = makeRoute(150, 5, params);
  const std::vector<std::uint8_t> image = encodeRoute(route, makeMeta(params));
  ASSERT_EQ(refusal(image), "");
  // WHEN any one byte is changed THEN the file is refused, naming what is damaged
  std::vector<std::uint8_t> damaged = image;
  const std::size_t header_bytes = getU32(image, kHeaderSizeAt);
  for (std::size_t at = 0; at < image.size(); ++at) {
    damaged[at] ^= 0x5A;
    const std::string error = refusal(damaged);
    ASSERT_NE(error, "") << "byte " << at;
    if (at >= header_bytes) {
      EXPECT_NE(error.find("block"), std::string::npos) << at << ": " << error;
    } else if (at >= kHeaderSizeAt + 4) {
      EXPECT_NE(error.find("header is damaged"), std::string::npos) << at << ": " << error;
    }
    damaged[at] = image[at];
  }
}

TEST(RouteFile, EveryTruncationIsRefused) {
  nav::RouteParams params = routeParams(8, 6);
  const nav::Route route = makeRoute(130, 6, params);
  const std::vector<std::uint8_t> image = encodeRoute(route, makeMeta(params));
  for (std::size_t n = 0; n < image.size(); ++n) {
    const std::vector<std::uint8_t> prefix(image.begin(),
                                           image.begin() + static_cast<std::ptrdiff_t>(n));
    ASSERT_NE(refusal(prefix), "") << n;
  }
  std::vector<std::uint8_t> longer = image;
  longer.push_back(0);
  EXPECT_NE(refusal(longer).find("unexpected bytes"), std::string::npos);
  EXPECT_NE(refusal({}).find("not a divsnav route file"), std::string::npos);
  const std::vector<std::uint8_t> truncated(image.begin(), image.end() - 100);
  EXPECT_NE(refusal(truncated).find("truncated"), std::string::npos);
}

/// A start view of a gradient with a seed-dependent pattern.
nav::StartView startView(int seed, double hfov_deg = 60.0) {
  nav::StartView v;
  v.width = nav::kStartViewWidth;
  v.height = nav::kStartViewHeight;
  v.hfov_deg = hfov_deg;
  for (std::size_t i = 0; i < v.pixels.size(); ++i) {
    v.pixels[i] = static_cast<std::uint8_t>((i * 7 + static_cast<std::size_t>(seed) * 13) % 251);
  }
  return v;
}

TEST(RouteFile, TheStartViewRoundTripsAtTheEnd) {
  // GIVEN a route whose meta carries a start view
  const nav::Route route = makeRoute(100, 5);
  RouteMeta meta = makeMeta(routeParams(), 1'797'544'200'123'456'789, true);
  meta.start_view = startView(3, meta.camera_hfov_deg);
  meta.start_view.timestamp_ns = 42;  // not stored
  ASSERT_EQ(routeEncodeError(route, meta), std::nullopt);
  // WHEN it is encoded
  const std::vector<std::uint8_t> image = encodeRoute(route, meta);
  // THEN the file is the one without it plus the 3080-byte section, flagged
  const std::vector<std::uint8_t> without =
      encodeRoute(route, makeMeta(routeParams(), meta.created_unix_ns, true));
  EXPECT_EQ(image.size(), without.size() + kRouteStartViewBytes);
  EXPECT_EQ(getU32(image, kFlagsAt), 0x3u);
  EXPECT_EQ(getU32(without, kFlagsAt), 0x1u);
  // AND decoding gives the view back (of the file's field of view), the route unchanged
  std::string error;
  const auto loaded = decodeRoute(image, &error);
  ASSERT_TRUE(loaded) << error;
  ASSERT_TRUE(loaded->meta.start_view.valid());
  EXPECT_EQ(loaded->meta.start_view.pixels, meta.start_view.pixels);
  EXPECT_EQ(loaded->meta.start_view.hfov_deg, meta.camera_hfov_deg);
  EXPECT_TRUE(loaded->meta.complete);
  EXPECT_TRUE(test::samePrefix(route, loaded->route, route.profileSize()));
  EXPECT_EQ(encodeRoute(loaded->route, loaded->meta), image);
}

TEST(RouteFile, AFileWithoutAStartViewStillLoads) {
  // GIVEN a file as divsd wrote them before the start view (no flag 2, nothing after the
  // blocks; the fuzz corpus' seeds are such files too)
  const std::vector<std::uint8_t> image = encodeRoute(makeRoute(80, 4), makeMeta());
  EXPECT_EQ(getU32(image, kFlagsAt) & 0x2u, 0u);
  // WHEN it is decoded THEN it loads, with an empty start view (the check is then skipped)
  std::string error;
  const auto loaded = decodeRoute(image, &error);
  ASSERT_TRUE(loaded) << error;
  EXPECT_FALSE(loaded->meta.start_view.valid());
}

TEST(RouteFile, ADamagedOrMissingStartViewIsRefused) {
  const nav::Route route = makeRoute(20, 6);
  RouteMeta meta = makeMeta();
  meta.start_view = startView(1, meta.camera_hfov_deg);
  const std::vector<std::uint8_t> image = encodeRoute(route, meta);
  // A pixel changed: its CRC.
  std::vector<std::uint8_t> edited = image;
  edited[edited.size() - 100] ^= 0x10;
  EXPECT_EQ(refusal(edited), "the start view is damaged (CRC-32C mismatch)");
  // Another size, resealed.
  edited = image;
  putLe(edited, edited.size() - kRouteStartViewBytes, 32, 2);
  EXPECT_EQ(refusal(resealed(edited)), "the start view is 32x48 where this divsd reads 64x48");
  // Flagged, but the section cut off; and a section without the flag.
  edited.assign(image.begin(), image.end() - static_cast<std::ptrdiff_t>(kRouteStartViewBytes));
  EXPECT_NE(refusal(edited).find("truncated"), std::string::npos);
  edited = image;
  putLe(edited, kFlagsAt, 0x0, 4);
  EXPECT_NE(refusal(resealed(edited)).find("unexpected bytes after its last block"),
            std::string::npos);
}

TEST(RouteFile, NewerVersionIsRefusedByNumber) {
  std::vector<std::uint8_t> image = encodeRoute(makeRoute(10), makeMeta());
  putLe(image, kVersionAt, 2, 2);
  EXPECT_EQ(refusal(resealed(image)), "format version 2, this divsd reads 1");
  putLe(image, kVersionAt, 0, 2);
  EXPECT_EQ(refusal(image), "format version 0, this divsd reads 1");
}

TEST(RouteFile, UnknownFlagsAreRefused) {
  std::vector<std::uint8_t> image = encodeRoute(makeRoute(10), makeMeta());
  putLe(image, kFlagsAt, 0x5, 4);
  EXPECT_NE(refusal(resealed(image)).find("unknown flags 0x4"), std::string::npos);
  putLe(image, kFlagsAt, 0x0, 4);
  std::string error;
  const auto loaded = decodeRoute(resealed(image), &error);
  ASSERT_TRUE(loaded) << error;
  EXPECT_FALSE(loaded->meta.complete);
}

TEST(RouteFile, ValuesBehindTheChecksumsAreValidated) {
  const nav::Route route = makeRoute(100, 9);
  const std::vector<std::uint8_t> image = encodeRoute(route, makeMeta());
  const std::size_t first_record = getU32(image, kHeaderSizeAt) + 8;
  const std::size_t record_bytes = routeRecordBytes(50, 32);
  const auto edited = [&](auto edit) {
    std::vector<std::uint8_t> copy = image;
    edit(copy);
    return refusal(resealed(copy));
  };
  const auto contains = [](const std::string& error, std::string_view part) {
    return error.find(part) != std::string::npos;
  };
  // A huge frame count is refused against the file size, before anything is allocated.
  EXPECT_TRUE(contains(edited([&](auto& c) { putLe(c, kFramesAt, 0xFFFFFFFFU, 4); }), "truncated"));
  EXPECT_TRUE(contains(edited([&](auto& c) { putLe(c, kVectorsAt, 5, 4); }), "vectors"));
  EXPECT_TRUE(contains(edited([&](auto& c) { putLe(c, kBinsAt, 200, 2); }), "d = 200"));
  EXPECT_TRUE(contains(edited([&](auto& c) { putLe(c, kCreatedAt, 0, 8); }), "creation time"));
  EXPECT_TRUE(
      contains(edited([&](auto& c) { putLe(c, kLengthAt, std::bit_cast<std::uint64_t>(99.0), 8); }),
               "length"));
  EXPECT_TRUE(
      contains(edited([&](auto& c) { putLe(c, kFxAt, std::bit_cast<std::uint64_t>(1.0), 8); }),
               "intrinsics"));
  // A parameter outside its descriptor's range, of another type, unknown, or invalid together.
  EXPECT_TRUE(contains(edited([&](auto& c) { putLe(c, paramValueAt(c, "divs.w"), 0, 8); }),
                       "divs.w = 0 is outside"));
  EXPECT_TRUE(contains(edited([&](auto& c) {
                         putLe(c, paramValueAt(c, "ground.camera_height"),
                               std::bit_cast<std::uint64_t>(std::nan("")), 8);
                       }),
                       "ground.camera_height"));
  EXPECT_TRUE(contains(edited([&](auto& c) { c[paramValueAt(c, "divs.w") - 1] = 1; }),
                       "not stored as an integer"));
  EXPECT_TRUE(contains(edited([&](auto& c) { c[paramValueAt(c, "divs.w") - 2] = 'z'; }),
                       "unknown parameter 'divs.z'"));
  EXPECT_TRUE(contains(edited([&](auto& c) { putLe(c, paramValueAt(c, "divs.e"), 50, 8); }),
                       "must be smaller than divs.d"));
  EXPECT_TRUE(contains(edited([&](auto& c) { c[paramValueAt(c, "divs.otsu_region") + 1] = 'X'; }),
                       "unknown value"));
  // Frames: NaN, a step backwards, stray vector data, unknown flags.
  const std::size_t frame10 = first_record + 10 * record_bytes;
  EXPECT_TRUE(contains(edited([&](auto& c) {
                         putLe(c, frame10 + 8, std::bit_cast<std::uint64_t>(std::nan("")), 8);
                       }),
                       "frame 10 holds a value that is not a finite number"));
  EXPECT_TRUE(contains(
      edited([&](auto& c) { putLe(c, frame10 + 8, std::bit_cast<std::uint64_t>(0.001), 8); }),
      "frame 10 goes backwards"));
  EXPECT_TRUE(contains(edited([&](auto& c) { c[first_record + 36] = 0x3; }), "unknown flags"));
  EXPECT_TRUE(contains(edited([&](auto& c) { c[first_record + 60] = 0x1; }), "vector data"));
  const std::size_t frame11 = frame10 + record_bytes;
  ASSERT_TRUE(route.record(11).has_vector);
  EXPECT_TRUE(contains(edited([&](auto& c) { c[frame11 + 36] = 0x0; }), "vector data"));
  // And the unedited image, resealed, is still accepted.
  EXPECT_EQ(edited([](auto&) {}), "");
}

TEST(RouteFile, UnwritableRoutesAreRefusedBeforeEncoding) {
  nav::Route empty;
  empty.reserve(1, 50, 32);
  empty.setParams(routeParams());
  EXPECT_EQ(routeEncodeError(empty, makeMeta()), "the route holds no frames");
  const nav::Route route = makeRoute(10);
  RouteMeta meta = makeMeta();
  meta.camera_width_px = 320;
  EXPECT_NE(routeEncodeError(route, meta)->find("camera size"), std::string::npos);
  meta = makeMeta();
  meta.camera_hfov_deg = 180.0;
  EXPECT_NE(routeEncodeError(route, meta)->find("field of view"), std::string::npos);
  nav::Route bad;
  bad.reserve(2, 50, 32);
  bad.setParams(routeParams());
  ASSERT_TRUE(bad.appendProfile(std::numeric_limits<double>::quiet_NaN(), 0.0, {}, {}));
  EXPECT_NE(routeEncodeError(bad, makeMeta())->find("not a finite number"), std::string::npos);
}

TEST(RouteFile, FuzzCorpusFilesAreValidAndRoundTrip) {
  // The fuzz target's seeds (tests/fuzz/corpus/route_file) are valid files of a few frames:
  // each decodes, and encoding what was decoded gives the very same bytes.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(DIVSNAV_ROUTE_CORPUS_DIR)) {
    const std::vector<std::uint8_t> image = test::readBytes(entry.path());
    std::string error;
    const auto loaded = decodeRoute(image, &error);
    ASSERT_TRUE(loaded) << entry.path() << ": " << error;
    EXPECT_EQ(encodeRoute(loaded->route, loaded->meta), image) << entry.path();
    EXPECT_LE(image.size(), 8192u) << entry.path() << " is not a small seed";
    ++files;
  }
  EXPECT_GE(files, 4);
}

TEST(RouteFile, AFileFromBeforeGroundDownscaleKeepsTheFrameItself) {
  // GIVEN a route written before the parameter ground_downscale existed (its floor grid sampled
  // the frame itself), which stores no such parameter
  const std::vector<std::uint8_t> image =
      test::readBytes(std::string(DIVSNAV_LEGACY_ROUTE_DIR) +
                      "/three_frames_d8_g6_before_ground_downscale.divsroute");
  ASSERT_TRUE(storesParam(image, "ground.ground_bins"));
  ASSERT_FALSE(storesParam(image, "ground.ground_downscale"));
  // WHEN it is read
  std::string error;
  const auto loaded = decodeRoute(image, &error);
  ASSERT_TRUE(loaded) << error;
  // THEN its floor grid is the frame's, whatever today's default: a replay with a downscaled
  // floor is refused by name rather than comparing floors sampled at two scales
  nav::RouteParams taught = loaded->route.params();
  EXPECT_EQ(taught.ground.downscale, 1);
  nav::RouteParams replay = taught;
  replay.ground.downscale = 2;
  const char* why = nav::incompatibility(taught, replay);
  ASSERT_NE(why, nullptr);
  EXPECT_NE(std::string(why).find("ground_downscale"), std::string::npos) << why;
  // AND written again, it stores the value, and reads back the same
  const std::vector<std::uint8_t> again = encodeRoute(loaded->route, loaded->meta);
  EXPECT_TRUE(storesParam(again, "ground.ground_downscale"));
  const auto reread = decodeRoute(again, &error);
  ASSERT_TRUE(reread) << error;
  EXPECT_EQ(reread->route.params().ground.downscale, 1);
}

}  // namespace
}  // namespace divsnav::daemon
