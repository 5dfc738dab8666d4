#pragma once

// The route file, STATE_DIR/routes/NAME.divsroute (DESIGN.md §4, §6): a versioned binary image
// of a nav::Route and what it was taught with. Pure: encoding and decoding touch no file.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/nav/route.h"
#include "divsnav/nav/start_view.h"

namespace divsnav::daemon {

/// \brief What a route file says about its route beyond nav::Route (which carries the DiVS
/// and floor parameters and the frame size in nav::Route::params()).
struct RouteMeta {
  std::int64_t created_unix_ns = 0;  ///< teach start, UTC, ns since the Unix epoch (realtime)
  bool complete = false;             ///< false: a teach interrupted after this checkpoint
  int camera_width_px = 0;           ///< must equal the route's params().width
  int camera_height_px = 0;          ///< must equal the route's params().height
  double camera_hfov_deg = 0.0;      ///< horizontal field of view, [1, 179] degrees
  /// What the camera saw where the teach started (nav::StartView, of camera_hfov_deg), which
  /// `replay start` checks the robot's position against; empty (not valid()) in files written
  /// before divsd kept it, and then the start is not checked. Its timestamp is not stored.
  nav::StartView start_view;

  /// \brief Focal length of the centred pinhole, pixels: (width / 2) / tan(hfov / 2).
  [[nodiscard]] double focal_px() const;
};

/// \brief RouteMeta for a route taught with \a params, created at \a created_unix_ns: the
/// camera size from \a params, the field of view from its floor parameters
/// (core::GroundParams::camera_hfov_deg), complete = false.
[[nodiscard]] RouteMeta makeRouteMeta(const nav::RouteParams& params, std::int64_t created_unix_ns);

/// \brief A decoded route file.
struct LoadedRoute {
  RouteMeta meta;
  nav::Route route;
};

/// \brief The format this build writes and the only one it reads.
inline constexpr std::uint16_t kRouteFormatVersion = 1;
/// \brief Selected frames per CRC-protected block of the body.
inline constexpr std::uint32_t kRouteFramesPerBlock = 64;
/// \brief Largest route file decodeRoute() accepts, bytes (about 2.3 million frames).
inline constexpr std::size_t kMaxRouteFileBytes = 512u << 20;

/// \brief Bytes of the start view's section at the end of a route file (3080: 0.0045 of the
/// 256 bytes per frame of a 10 m route of 667 frames, a one-off record).
inline constexpr std::size_t kRouteStartViewBytes = 2 + 2 + nav::kStartViewPixels + 4;

/// \brief Bytes of one frame record in a file of \a bins change bins and \a ground_bins ground
/// bins: 225 at d = 50, g = 32 (the file then needs ≤ 256 bytes per selected frame).
[[nodiscard]] std::size_t routeRecordBytes(int bins, int ground_bins);

/// \brief Why \a route with \a meta cannot be written (one sentence), or std::nullopt: an empty
/// route, d or g beyond nav::kMaxRecordBins / kMaxRecordGroundBins or not the route's
/// parameters, parameters out of range, a camera size other than the route's, a field of view
/// outside [1, 179] degrees, or a value decodeRoute() would refuse (NaN, decreasing distance):
/// it encodes the route and decodes the image once.
/// \param[out] image when given and the route can be written: its encodeRoute() image.
[[nodiscard]] std::optional<std::string> routeEncodeError(
    const nav::Route& route, const RouteMeta& meta, std::vector<std::uint8_t>* image = nullptr);

/// \brief The file image of \a route with \a meta (format version 1, little-endian).
///
/// Layout: a header (magic "DIVSROUT", version, units, header size, flags, counts, d, g,
/// record size, frames per block, creation time, length, camera size and intrinsics, then every
/// core::DivsParams and core::GroundParams parameter by name, as their forEach…Param()
/// descriptors list them, then a CRC-32C of the header), then blocks of up to
/// kRouteFramesPerBlock frame records, each block with its index, frame count and CRC-32C;
/// then, when meta.start_view is valid (header flag 2, kRouteStartViewBytes), the start view:
/// its width and height (u16 each), its pixels row by row, a CRC-32C of the section. A file
/// without flag 2 (every file written before the start view existed) is the same version 1;
/// a divsd from before refuses one with it ("unknown flags 0x2 (written by a newer divsd?)").
/// Requires routeEncodeError(route, meta) to be std::nullopt (otherwise decodeRoute() refuses
/// the result). Not real-time safe (allocates).
[[nodiscard]] std::vector<std::uint8_t> encodeRoute(const nav::Route& route, const RouteMeta& meta);

/// \brief Decodes and validates a route file image: magic, version (a newer one is refused
/// with "format version N, this divsd reads 1"), units, flags, sizes and counts against the
/// image size (before anything is allocated), every CRC, every parameter against its
/// descriptor's range and the method's own checks, the camera intrinsics, and every frame
/// (finite values, non-decreasing time and distance, the stated length and vector count).
/// \param[out] error when refused: one sentence saying why (may be nullptr).
/// \return the route, or std::nullopt. Never crashes on any input; allocates at most a small
/// multiple of the image size. Thread-safe (no shared state).
[[nodiscard]] std::optional<LoadedRoute> decodeRoute(std::span<const std::uint8_t> image,
                                                     std::string* error);

/// \brief Recomputes every CRC of a version-1 image in place, as far as its header's sizes
/// describe blocks within the image. For tests and fuzzing (to reach the checks behind the
/// CRCs); the store never calls it.
void resealRouteImage(std::span<std::uint8_t> image);

}  // namespace divsnav::daemon
