#include "divsnav/daemon/route_file.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "divsnav/core/ground_profile.h"
#include "divsnav/core/params.h"
#include "divsnav/daemon/crc32c.h"

namespace divsnav::daemon {
namespace {

constexpr std::array<std::uint8_t, 8> kMagic = {'D', 'I', 'V', 'S', 'R', 'O', 'U', 'T'};
constexpr std::uint16_t kUnitsSi = 1;  // m, s, rad, m/s, rad/s; created time: UTC ns
constexpr std::uint32_t kFlagComplete = 1U;
constexpr std::uint32_t kFlagStartView = 2U;  // the start view's section follows the blocks
constexpr std::uint32_t kKnownFlags = kFlagComplete | kFlagStartView;
constexpr std::uint8_t kRecordHasVector = 1U;

// The fixed part of the header, before the parameters (offsets in the file).
constexpr std::size_t kOffsetVersion = 8;
constexpr std::size_t kOffsetHeaderSize = 12;
constexpr std::size_t kFixedHeaderBytes = 106;  // through the parameter count
constexpr std::size_t kMaxHeaderBytes = 16384;
constexpr std::size_t kMaxParams = 256;
constexpr std::size_t kBlockOverheadBytes = 12;  // index, frame count, CRC
constexpr std::size_t kProfileRecordBytes = 37;  // 2 doubles, 5 floats, flags
constexpr std::uint32_t kMaxFramesPerBlock = 65536;
constexpr double kMinHfov_deg = 1.0;    // as core::GroundParams' camera_hfov descriptor, and
constexpr double kMaxHfov_deg = 179.0;  // short of a pinhole's 180 degrees

enum class WireKind : std::uint8_t { kInteger = 0, kReal = 1, kEnum = 2, kBool = 3 };

// ---- little-endian writing --------------------------------------------------------------

class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { unsignedLe(v, 2); }
  void u32(std::uint32_t v) { unsignedLe(v, 4); }
  void u64(std::uint64_t v) { unsignedLe(v, 8); }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void text(std::string_view s) {  // length-prefixed, at most 255 bytes
    const std::size_t n = std::min<std::size_t>(s.size(), 255);
    u8(static_cast<std::uint8_t>(n));
    out_.insert(out_.end(), s.begin(), s.begin() + static_cast<std::ptrdiff_t>(n));
  }
  void zeros(std::size_t n) { out_.insert(out_.end(), n, std::uint8_t{0}); }
  [[nodiscard]] std::size_t size() const { return out_.size(); }

 private:
  void unsignedLe(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) {
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
  }
  std::vector<std::uint8_t>& out_;
};

// ---- little-endian reading, bounds-checked ------------------------------------------------

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> data) : data_(data) {}
  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] std::size_t position() const { return position_; }
  std::uint8_t u8() { return static_cast<std::uint8_t>(unsignedLe(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(unsignedLe(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(unsignedLe(4)); }
  std::uint64_t u64() { return unsignedLe(8); }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  float f32() { return std::bit_cast<float>(u32()); }
  double f64() { return std::bit_cast<double>(u64()); }
  std::string_view text() {
    const std::size_t n = u8();
    if (!ok_ || data_.size() - position_ < n) {
      ok_ = false;
      return {};
    }
    const auto* begin = reinterpret_cast<const char*>(data_.data() + position_);
    position_ += n;
    return {begin, n};
  }
  void skip(std::size_t n) {
    if (!ok_ || data_.size() - position_ < n) {
      ok_ = false;
      return;
    }
    position_ += n;
  }
  /// True when the next \a n bytes are all zero (and consumes them).
  bool zeros(std::size_t n) {
    if (!ok_ || data_.size() - position_ < n) {
      ok_ = false;
      return false;
    }
    const auto begin = data_.begin() + static_cast<std::ptrdiff_t>(position_);
    position_ += n;
    return std::all_of(begin, begin + static_cast<std::ptrdiff_t>(n),
                       [](std::uint8_t b) { return b == 0; });
  }

 private:
  std::uint64_t unsignedLe(int bytes) {
    if (!ok_ || data_.size() - position_ < static_cast<std::size_t>(bytes)) {
      ok_ = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) {
      v |= static_cast<std::uint64_t>(data_[position_ + static_cast<std::size_t>(i)]) << (8 * i);
    }
    position_ += static_cast<std::size_t>(bytes);
    return v;
  }
  std::span<const std::uint8_t> data_;
  std::size_t position_ = 0;
  bool ok_ = true;
};

std::uint32_t readU32At(std::span<const std::uint8_t> image, std::size_t offset) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) {
    v |= static_cast<std::uint32_t>(image[offset + static_cast<std::size_t>(i)]) << (8 * i);
  }
  return v;
}

void writeU32At(std::span<std::uint8_t> image, std::size_t offset, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    image[offset + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }
}

std::string number(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

/// \a text as it may appear in an error sentence: printable ASCII, anything else as '?'.
std::string printable(std::string_view text) {
  std::string out(text.substr(0, 64));
  for (char& c : out) {
    if (c < 0x20 || c > 0x7e) {
      c = '?';
    }
  }
  return out;
}

/// True for a parameter name as the encoder writes them: [a-z0-9_.], 1 to 64 bytes.
bool plausibleName(std::string_view name) {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.';
  });
}

// ---- the parameters, by their descriptors ---------------------------------------------------

/// Calls visit(prefix, info, field) for every parameter a route file stores.
template <typename Divs, typename Ground, typename Visitor>
void forEachStoredParam(Divs& divs, Ground& ground, Visitor&& visit) {
  core::forEachParam(divs, [&](const core::ParamInfo& info, auto& field) {
    visit(std::string_view("divs."), info, field);
  });
  core::forEachGroundParam(ground, [&](const core::ParamInfo& info, auto& field) {
    visit(std::string_view("ground."), info, field);
  });
}

template <typename T>
void writeParam(Writer& w, std::string_view prefix, const core::ParamInfo& info, const T& field) {
  std::string name(prefix);
  name += info.name;
  w.text(name);
  if constexpr (std::is_same_v<T, bool>) {
    w.u8(static_cast<std::uint8_t>(WireKind::kBool));
    w.u8(field ? 1 : 0);
  } else if constexpr (std::is_same_v<T, int>) {
    w.u8(static_cast<std::uint8_t>(WireKind::kInteger));
    w.i64(field);
  } else if constexpr (std::is_same_v<T, double>) {
    w.u8(static_cast<std::uint8_t>(WireKind::kReal));
    w.f64(field);
  } else {
    w.u8(static_cast<std::uint8_t>(WireKind::kEnum));
    const auto index = static_cast<std::size_t>(field);
    w.text(index < info.spellings.size() ? info.spellings[index] : std::string_view("?"));
  }
}

/// One stored parameter as read from the file.
struct WireParam {
  std::string_view name;
  WireKind kind = WireKind::kInteger;
  std::int64_t integer = 0;
  double real = 0.0;
  std::string_view spelling;
};

/// Assigns \a p to \a field if \a p fits its descriptor \a info; otherwise the reason.
template <typename T>
std::optional<std::string> assignParam(const WireParam& p, const core::ParamInfo& info, T& field) {
  const std::string name(p.name);
  constexpr core::ParamKind kind = core::paramKindOf<T>();
  if constexpr (kind == core::ParamKind::kBool) {
    if (p.kind != WireKind::kBool || p.integer < 0 || p.integer > 1) {
      return "parameter " + name + " is not stored as an on/off value";
    }
    field = p.integer != 0;
  } else if constexpr (kind == core::ParamKind::kInteger) {
    if (p.kind != WireKind::kInteger) {
      return "parameter " + name + " is not stored as an integer";
    }
    if (static_cast<double>(p.integer) < info.min || static_cast<double>(p.integer) > info.max) {
      return "parameter " + name + " = " + std::to_string(p.integer) + " is outside [" +
             number(info.min) + ", " + number(info.max) + "]";
    }
    field = static_cast<int>(p.integer);
  } else if constexpr (kind == core::ParamKind::kReal) {
    if (p.kind != WireKind::kReal) {
      return "parameter " + name + " is not stored as a real number";
    }
    if (!std::isfinite(p.real) || p.real < info.min || p.real > info.max) {
      return "parameter " + name + " = " + number(p.real) + " is outside [" + number(info.min) +
             ", " + number(info.max) + "]";
    }
    field = p.real;
  } else {
    if (p.kind != WireKind::kEnum) {
      return "parameter " + name + " is not stored as a name";
    }
    for (std::size_t i = 0; i < info.spellings.size(); ++i) {
      if (info.spellings[i] == p.spelling) {
        field = static_cast<T>(i);
        return std::nullopt;
      }
    }
    return "parameter " + name + " has the unknown value '" + printable(p.spelling) + "'";
  }
  return std::nullopt;
}

bool finite(double v) {
  return std::isfinite(v);
}
bool finite(float v) {
  return std::isfinite(v);
}

// ---- the header ---------------------------------------------------------------------------

struct Header {
  std::uint32_t header_bytes = 0;
  std::uint32_t flags = 0;
  std::uint32_t frame_count = 0;
  std::uint32_t vector_count = 0;
  int bins = 0;
  int ground_bins = 0;
  std::uint32_t record_bytes = 0;
  std::uint32_t frames_per_block = 0;
  std::int64_t created_unix_ns = 0;
  double length_m = 0.0;
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  double hfov_deg = 0.0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  core::DivsParams divs;
  core::GroundParams ground;
};

std::uint64_t blocksFor(std::uint64_t frames, std::uint64_t per_block) {
  return per_block == 0 ? 0 : (frames + per_block - 1) / per_block;
}

/// Relative agreement of two intrinsics.
bool agrees(double stored, double expected) {
  return std::isfinite(stored) && std::isfinite(expected) &&
         std::abs(stored - expected) <= 1e-6 * std::max(1.0, std::abs(expected));
}

std::optional<std::string> parseHeader(std::span<const std::uint8_t> image, Header& h) {
  if (image.size() < kMagic.size() || !std::equal(kMagic.begin(), kMagic.end(), image.begin())) {
    return "not a divsnav route file (it does not start with \"DIVSROUT\")";
  }
  if (image.size() < kOffsetHeaderSize + 4) {
    return "the file is truncated within its header (" + std::to_string(image.size()) + " bytes)";
  }
  const auto version =
      static_cast<std::uint16_t>(image[kOffsetVersion] | (image[kOffsetVersion + 1] << 8));
  if (version != kRouteFormatVersion) {
    return "format version " + std::to_string(version) + ", this divsd reads " +
           std::to_string(kRouteFormatVersion);
  }
  h.header_bytes = readU32At(image, kOffsetHeaderSize);
  if (h.header_bytes < kFixedHeaderBytes + 4 || h.header_bytes > kMaxHeaderBytes) {
    return "the header declares an impossible size of " + std::to_string(h.header_bytes) + " bytes";
  }
  if (image.size() < h.header_bytes) {
    return "the file is truncated within its header (" + std::to_string(image.size()) +
           " bytes, the header alone has " + std::to_string(h.header_bytes) + ")";
  }
  const auto header = image.first(h.header_bytes - 4);
  if (crc32c(header) != readU32At(image, h.header_bytes - 4)) {
    return "the header is damaged (CRC-32C mismatch)";
  }
  Reader r(header);
  r.skip(kMagic.size() + 2);  // magic and version, checked above
  if (const std::uint16_t units = r.u16(); units != kUnitsSi) {
    return "unknown units declaration " + std::to_string(units) + " (this divsd reads 1: SI)";
  }
  (void)r.u32();  // the header size, read above
  h.flags = r.u32();
  if ((h.flags & ~kKnownFlags) != 0) {
    std::ostringstream out;
    out << "unknown flags 0x" << std::hex << (h.flags & ~kKnownFlags)
        << " (written by a newer divsd?)";
    return out.str();
  }
  h.frame_count = r.u32();
  h.vector_count = r.u32();
  h.bins = r.u16();
  h.ground_bins = r.u16();
  h.record_bytes = r.u32();
  h.frames_per_block = r.u32();
  h.created_unix_ns = r.i64();
  h.length_m = r.f64();
  h.width_px = r.u32();
  h.height_px = r.u32();
  h.hfov_deg = r.f64();
  h.fx_px = r.f64();
  h.fy_px = r.f64();
  h.cx_px = r.f64();
  h.cy_px = r.f64();
  const std::size_t param_count = r.u16();
  if (!r.ok() || r.position() != kFixedHeaderBytes) {
    return "the header is truncated";
  }
  if (h.bins < 2 || h.bins > nav::kMaxRecordBins) {
    return "d = " + std::to_string(h.bins) + " is outside [2, " +
           std::to_string(nav::kMaxRecordBins) + "], the change-vector bins divsd stores";
  }
  if (h.ground_bins > nav::kMaxRecordGroundBins) {
    return "g = " + std::to_string(h.ground_bins) + " exceeds " +
           std::to_string(nav::kMaxRecordGroundBins) + ", the ground-vector bins divsd stores";
  }
  if (h.record_bytes != routeRecordBytes(h.bins, h.ground_bins)) {
    return "the header declares " + std::to_string(h.record_bytes) +
           " bytes per frame where d and g need " +
           std::to_string(routeRecordBytes(h.bins, h.ground_bins));
  }
  if (h.frames_per_block == 0 || h.frames_per_block > kMaxFramesPerBlock) {
    return "the header declares " + std::to_string(h.frames_per_block) + " frames per block";
  }
  if (h.frame_count == 0) {
    return "the route holds no frames";
  }
  if (h.vector_count > h.frame_count) {
    return "the header declares more vectors (" + std::to_string(h.vector_count) +
           ") than frames (" + std::to_string(h.frame_count) + ")";
  }
  // The whole file's size follows from the header: check it before anything is allocated.
  const std::uint64_t expected =
      h.header_bytes + blocksFor(h.frame_count, h.frames_per_block) * kBlockOverheadBytes +
      static_cast<std::uint64_t>(h.frame_count) * h.record_bytes +
      ((h.flags & kFlagStartView) != 0 ? kRouteStartViewBytes : 0);
  if (image.size() < expected) {
    return "the file is truncated: " + std::to_string(image.size()) + " bytes where its header " +
           "describes " + std::to_string(expected);
  }
  if (image.size() > expected) {
    return "the file has " + std::to_string(image.size() - expected) +
           " unexpected bytes after its last block";
  }
  if (h.created_unix_ns <= 0) {
    return "the creation time " + std::to_string(h.created_unix_ns) + " ns is not after 1970";
  }
  if (!finite(h.length_m) || h.length_m < 0.0) {
    return "the route length " + number(h.length_m) + " m is not a distance";
  }
  if (h.width_px < 1 || h.width_px > 65535 || h.height_px < 1 || h.height_px > 65535) {
    return "the camera size " + std::to_string(h.width_px) + "x" + std::to_string(h.height_px) +
           " is impossible";
  }
  if (!(h.hfov_deg >= kMinHfov_deg && h.hfov_deg <= kMaxHfov_deg)) {
    return "the camera field of view " + number(h.hfov_deg) + " deg is outside [" +
           number(kMinHfov_deg) + ", " + number(kMaxHfov_deg) + "]";
  }
  RouteMeta intrinsics;
  intrinsics.camera_width_px = static_cast<int>(h.width_px);
  intrinsics.camera_hfov_deg = h.hfov_deg;
  if (!agrees(h.fx_px, intrinsics.focal_px()) || !agrees(h.fy_px, h.fx_px) ||
      !agrees(h.cx_px, 0.5 * h.width_px) || !agrees(h.cy_px, 0.5 * h.height_px)) {
    return "the camera intrinsics (fx " + number(h.fx_px) + ", fy " + number(h.fy_px) + ", cx " +
           number(h.cx_px) + ", cy " + number(h.cy_px) +
           " px) are not a centred pinhole of the stated field of view";
  }
  // The parameters, by name: every stored one must be known and valid; one that is not stored
  // (a file from before the parameter existed) keeps its default — but ground_downscale is set
  // to what such files were taught with, the frame itself, whatever its default may become.
  h.ground.downscale = 1;
  if (param_count > kMaxParams) {
    return "the header declares " + std::to_string(param_count) + " parameters";
  }
  std::vector<std::string_view> seen;
  for (std::size_t i = 0; i < param_count; ++i) {
    WireParam p;
    p.name = r.text();
    p.kind = static_cast<WireKind>(r.u8());
    switch (p.kind) {
      case WireKind::kInteger:
        p.integer = r.i64();
        break;
      case WireKind::kReal:
        p.real = r.f64();
        break;
      case WireKind::kBool:
        p.integer = r.u8();
        break;
      case WireKind::kEnum:
        p.spelling = r.text();
        break;
      default:
        return "parameter " + std::to_string(i + 1) + " has an unknown type";
    }
    if (!r.ok()) {
      return "the header's parameter list is truncated";
    }
    if (!plausibleName(p.name)) {
      return "parameter " + std::to_string(i + 1) + " has an invalid name '" + printable(p.name) +
             "'";
    }
    if (std::find(seen.begin(), seen.end(), p.name) != seen.end()) {
      return "parameter " + std::string(p.name) + " is stored twice";
    }
    seen.push_back(p.name);
    bool known = false;
    std::optional<std::string> error;
    forEachStoredParam(h.divs, h.ground,
                       [&](std::string_view prefix, const core::ParamInfo& info, auto& field) {
                         if (known || p.name.size() != prefix.size() + info.name.size() ||
                             p.name.substr(0, prefix.size()) != prefix ||
                             p.name.substr(prefix.size()) != info.name) {
                           return;
                         }
                         known = true;
                         error = assignParam(p, info, field);
                       });
    if (!known) {
      return "unknown parameter '" + std::string(p.name) + "' (written by a newer divsd?)";
    }
    if (error) {
      return error;
    }
  }
  if (r.position() != header.size()) {
    return "the header has " + std::to_string(header.size() - r.position()) +
           " unexpected bytes after its parameters";
  }
  if (auto error = core::validate(h.divs)) {
    return "the DiVS parameters are invalid: " + *error;
  }
  if (auto error = core::validate(h.ground)) {
    return "the floor parameters are invalid: " + *error;
  }
  if (auto error = core::validateForImage(h.divs, static_cast<int>(h.width_px),
                                          static_cast<int>(h.height_px))) {
    return "the DiVS parameters do not fit the camera: " + *error;
  }
  if (h.bins != h.divs.bins) {
    return "the header's d = " + std::to_string(h.bins) +
           " is not the parameter divs.d = " + std::to_string(h.divs.bins);
  }
  if (h.ground_bins != h.ground.bins) {
    return "the header's g = " + std::to_string(h.ground_bins) +
           " is not the parameter ground.ground_bins = " + std::to_string(h.ground.bins);
  }
  return std::nullopt;
}

// ---- frame records ------------------------------------------------------------------------

void writeRecord(Writer& w, const nav::RouteFrameRecord& f, int bins, int ground_bins) {
  w.f64(f.time_s);
  w.f64(f.distance_m);
  w.f32(f.x_m);
  w.f32(f.y_m);
  w.f32(f.theta_rad);
  w.f32(f.linear_mps);
  w.f32(f.angular_radps);
  w.u8(f.has_vector ? kRecordHasVector : 0);
  if (!f.has_vector) {
    w.zeros(routeRecordBytes(bins, ground_bins) - kProfileRecordBytes);
    return;
  }
  w.f64(f.vector_time_s);
  w.f64(f.vector_distance_m);
  w.f32(f.scale);
  for (int i = 0; i < bins; ++i) {
    w.u16(f.codes[static_cast<std::size_t>(i)]);
  }
  if (ground_bins > 0) {
    w.f32(f.ground_scale);
    for (int i = 0; i < ground_bins; ++i) {
      w.u16(f.ground_codes[static_cast<std::size_t>(i)]);
    }
  }
}

/// Reads frame \a index into \a f; the reason when it is not a valid frame after \a previous.
std::optional<std::string> readRecord(Reader& r, std::size_t index, const Header& h,
                                      const nav::RouteFrameRecord* previous,
                                      const nav::RouteFrameRecord* previous_vector,
                                      nav::RouteFrameRecord& f) {
  const auto where = [index] { return "frame " + std::to_string(index); };
  f = nav::RouteFrameRecord{};
  f.bins = static_cast<std::uint16_t>(h.bins);
  f.ground_bins = static_cast<std::uint16_t>(h.ground_bins);
  f.selection_index = static_cast<std::uint32_t>(index);
  f.time_s = r.f64();
  f.distance_m = r.f64();
  f.x_m = r.f32();
  f.y_m = r.f32();
  f.theta_rad = r.f32();
  f.linear_mps = r.f32();
  f.angular_radps = r.f32();
  const std::uint8_t flags = r.u8();
  if (!finite(f.time_s) || !finite(f.distance_m) || !finite(f.x_m) || !finite(f.y_m) ||
      !finite(f.theta_rad) || !finite(f.linear_mps) || !finite(f.angular_radps)) {
    return where() + " holds a value that is not a finite number";
  }
  if (f.time_s < 0.0 || f.distance_m < 0.0) {
    return where() + " has a negative time or distance";
  }
  if (previous != nullptr && (f.distance_m < previous->distance_m || f.time_s < previous->time_s)) {
    return where() + " goes backwards in distance or time";
  }
  if ((flags & ~kRecordHasVector) != 0) {
    return where() + " has unknown flags";
  }
  if ((flags & kRecordHasVector) == 0) {
    if (!r.zeros(h.record_bytes - kProfileRecordBytes)) {
      return where() + " has no vector but holds vector data";
    }
    return std::nullopt;
  }
  f.has_vector = true;
  f.vector_time_s = r.f64();
  f.vector_distance_m = r.f64();
  f.scale = r.f32();
  for (int i = 0; i < h.bins; ++i) {
    f.codes[static_cast<std::size_t>(i)] = r.u16();
  }
  if (h.ground_bins > 0) {
    f.ground_scale = r.f32();
    for (int i = 0; i < h.ground_bins; ++i) {
      f.ground_codes[static_cast<std::size_t>(i)] = r.u16();
    }
  }
  if (!finite(f.vector_time_s) || !finite(f.vector_distance_m) || !finite(f.scale) ||
      !finite(f.ground_scale) || f.scale < 0.0f || f.ground_scale < 0.0f || f.vector_time_s < 0.0 ||
      f.vector_distance_m < 0.0) {
    return where() + "'s vector holds a value that is not a finite non-negative number";
  }
  if (previous_vector != nullptr && (f.vector_distance_m < previous_vector->vector_distance_m ||
                                     f.vector_time_s < previous_vector->vector_time_s)) {
    return where() + "'s vector goes backwards in distance or time";
  }
  return std::nullopt;
}

}  // namespace

double RouteMeta::focal_px() const {
  return 0.5 * camera_width_px / std::tan(0.5 * camera_hfov_deg * 3.14159265358979323846 / 180.0);
}

RouteMeta makeRouteMeta(const nav::RouteParams& params, std::int64_t created_unix_ns) {
  RouteMeta meta;
  meta.created_unix_ns = created_unix_ns;
  meta.complete = false;
  meta.camera_width_px = params.width;
  meta.camera_height_px = params.height;
  meta.camera_hfov_deg = params.ground.camera_hfov_deg;
  return meta;
}

std::size_t routeRecordBytes(int bins, int ground_bins) {
  const auto d = static_cast<std::size_t>(std::max(bins, 0));
  const auto g = static_cast<std::size_t>(std::max(ground_bins, 0));
  return kProfileRecordBytes + 16 + 4 + 2 * d + (g > 0 ? 4 + 2 * g : 0);
}

std::vector<std::uint8_t> encodeRoute(const nav::Route& route, const RouteMeta& meta) {
  const nav::RouteParams& params = route.params();
  const int d = route.bins();
  const int g = route.groundBins();
  const std::size_t frames = route.profileSize();
  const std::size_t record_bytes = routeRecordBytes(d, g);
  std::vector<std::uint8_t> out;
  out.reserve(kFixedHeaderBytes + 1024 +
              blocksFor(frames, kRouteFramesPerBlock) * kBlockOverheadBytes +
              frames * record_bytes);
  Writer w(out);
  for (const std::uint8_t c : kMagic) {
    w.u8(c);
  }
  w.u16(kRouteFormatVersion);
  w.u16(kUnitsSi);
  w.u32(0);  // header size, patched below
  w.u32((meta.complete ? kFlagComplete : 0) | (meta.start_view.valid() ? kFlagStartView : 0));
  w.u32(static_cast<std::uint32_t>(frames));
  w.u32(static_cast<std::uint32_t>(route.vectorCount()));
  w.u16(static_cast<std::uint16_t>(d));
  w.u16(static_cast<std::uint16_t>(g));
  w.u32(static_cast<std::uint32_t>(record_bytes));
  w.u32(kRouteFramesPerBlock);
  w.i64(meta.created_unix_ns);
  w.f64(route.length_m());
  w.u32(static_cast<std::uint32_t>(meta.camera_width_px));
  w.u32(static_cast<std::uint32_t>(meta.camera_height_px));
  w.f64(meta.camera_hfov_deg);
  const double focal = meta.focal_px();
  w.f64(focal);
  w.f64(focal);
  w.f64(0.5 * meta.camera_width_px);
  w.f64(0.5 * meta.camera_height_px);
  const std::size_t count_at = w.size();
  w.u16(0);  // parameter count, patched below
  std::uint16_t count = 0;
  forEachStoredParam(params.divs, params.ground,
                     [&](std::string_view prefix, const core::ParamInfo& info, const auto& field) {
                       writeParam(w, prefix, info, field);
                       ++count;
                     });
  out[count_at] = static_cast<std::uint8_t>(count);
  out[count_at + 1] = static_cast<std::uint8_t>(count >> 8);
  const auto header_bytes = static_cast<std::uint32_t>(out.size() + 4);
  writeU32At(out, kOffsetHeaderSize, header_bytes);
  w.u32(crc32c(out));

  for (std::size_t first = 0, block = 0; first < frames; first += kRouteFramesPerBlock, ++block) {
    const std::size_t begin = out.size();
    const std::size_t n = std::min<std::size_t>(kRouteFramesPerBlock, frames - first);
    w.u32(static_cast<std::uint32_t>(block));
    w.u32(static_cast<std::uint32_t>(n));
    for (std::size_t i = first; i < first + n; ++i) {
      writeRecord(w, route.record(i), d, g);
    }
    w.u32(crc32c(std::span<const std::uint8_t>(out).subspan(begin)));
  }
  if (meta.start_view.valid()) {
    const std::size_t begin = out.size();
    w.u16(meta.start_view.width);
    w.u16(meta.start_view.height);
    out.insert(out.end(), meta.start_view.pixels.begin(), meta.start_view.pixels.end());
    w.u32(crc32c(std::span<const std::uint8_t>(out).subspan(begin)));
  }
  return out;
}

std::optional<LoadedRoute> decodeRoute(std::span<const std::uint8_t> image, std::string* error) {
  const auto fail = [error](std::string message) -> std::optional<LoadedRoute> {
    if (error != nullptr) {
      *error = std::move(message);
    }
    return std::nullopt;
  };
  Header h;
  if (auto problem = parseHeader(image, h)) {
    return fail(std::move(*problem));
  }
  LoadedRoute loaded;
  loaded.meta.created_unix_ns = h.created_unix_ns;
  loaded.meta.complete = (h.flags & kFlagComplete) != 0;
  loaded.meta.camera_width_px = static_cast<int>(h.width_px);
  loaded.meta.camera_height_px = static_cast<int>(h.height_px);
  loaded.meta.camera_hfov_deg = h.hfov_deg;
  nav::Route& route = loaded.route;
  // The frame count was checked against the image size: this allocation is bounded by it.
  route.reserve(h.frame_count, h.bins, h.ground_bins);
  route.setParams(nav::RouteParams{h.divs, h.ground, static_cast<int>(h.width_px),
                                   static_cast<int>(h.height_px)});

  const std::uint64_t blocks = blocksFor(h.frame_count, h.frames_per_block);
  std::size_t offset = h.header_bytes;
  nav::RouteFrameRecord previous;
  nav::RouteFrameRecord previous_vector;
  bool have_vector = false;
  nav::RouteFrameRecord frame;
  std::size_t index = 0;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::size_t n =
        std::min<std::size_t>(h.frames_per_block, h.frame_count - b * h.frames_per_block);
    const std::size_t block_bytes = kBlockOverheadBytes + n * h.record_bytes;
    const auto block = image.subspan(offset, block_bytes);  // within: the size was checked
    const std::string which = "block " + std::to_string(b + 1) + " of " + std::to_string(blocks);
    if (crc32c(block.first(block_bytes - 4)) != readU32At(block, block_bytes - 4)) {
      return fail(which + " is damaged (CRC-32C mismatch)");
    }
    Reader r(block.first(block_bytes - 4));
    if (r.u32() != b || r.u32() != n) {
      return fail(which + " has the wrong index or frame count");
    }
    for (std::size_t i = 0; i < n; ++i, ++index) {
      if (auto problem = readRecord(r, index, h, index > 0 ? &previous : nullptr,
                                    have_vector ? &previous_vector : nullptr, frame)) {
        return fail(std::move(*problem));
      }
      if (frame.has_vector) {
        if (route.vectorCount() >= h.vector_count) {
          return fail("the route holds more vectors than its header's " +
                      std::to_string(h.vector_count));
        }
        previous_vector = frame;
        have_vector = true;
      }
      if (!route.append(frame)) {
        return fail("frame " + std::to_string(index) + " cannot be stored");  // not reached
      }
      previous = frame;
    }
    offset += block_bytes;
  }
  if ((h.flags & kFlagStartView) != 0) {
    const auto section = image.subspan(offset, kRouteStartViewBytes);  // the size was checked
    if (crc32c(section.first(kRouteStartViewBytes - 4)) !=
        readU32At(section, kRouteStartViewBytes - 4)) {
      return fail("the start view is damaged (CRC-32C mismatch)");
    }
    Reader r(section);
    const std::uint16_t width = r.u16();
    const std::uint16_t height = r.u16();
    if (width != nav::kStartViewWidth || height != nav::kStartViewHeight) {
      return fail("the start view is " + std::to_string(width) + "x" + std::to_string(height) +
                  " where this divsd reads " + std::to_string(nav::kStartViewWidth) + "x" +
                  std::to_string(nav::kStartViewHeight));
    }
    nav::StartView& view = loaded.meta.start_view;
    view.width = width;
    view.height = height;
    view.hfov_deg = h.hfov_deg;
    std::copy_n(section.begin() + 4, nav::kStartViewPixels, view.pixels.begin());
  }
  if (route.vectorCount() != h.vector_count) {
    return fail("the route holds " + std::to_string(route.vectorCount()) +
                " vectors where its header declares " + std::to_string(h.vector_count));
  }
  if (route.length_m() != h.length_m) {
    return fail("the route's last frame is at " + number(route.length_m()) +
                " m where its header declares a length of " + number(h.length_m) + " m");
  }
  return loaded;
}

std::optional<std::string> routeEncodeError(const nav::Route& route, const RouteMeta& meta,
                                            std::vector<std::uint8_t>* image) {
  const nav::RouteParams& params = route.params();
  if (route.empty()) {
    return "the route holds no frames";
  }
  if (!route.recordable()) {
    return "d = " + std::to_string(route.bins()) +
           " and g = " + std::to_string(route.groundBins()) +
           " exceed what divsd stores (d <= " + std::to_string(nav::kMaxRecordBins) +
           ", g <= " + std::to_string(nav::kMaxRecordGroundBins) + ")";
  }
  if (route.bins() != params.divs.bins || route.groundBins() != params.ground.bins) {
    return "the route's vectors are not of its parameters' d and g";
  }
  if (meta.camera_width_px != params.width || meta.camera_height_px != params.height) {
    return "the camera size " + std::to_string(meta.camera_width_px) + "x" +
           std::to_string(meta.camera_height_px) + " is not the route's " +
           std::to_string(params.width) + "x" + std::to_string(params.height);
  }
  if (route.profileSize() > 0xffffffffU) {
    return "the route has too many frames";
  }
  // Whatever decodeRoute() would refuse: encode and decode once.
  std::vector<std::uint8_t> encoded = encodeRoute(route, meta);
  std::string error;
  if (!decodeRoute(encoded, &error)) {
    return error;
  }
  if (image != nullptr) {
    *image = std::move(encoded);
  }
  return std::nullopt;
}

void resealRouteImage(std::span<std::uint8_t> image) {
  if (image.size() < kFixedHeaderBytes + 4) {
    return;
  }
  const std::uint32_t header_bytes = readU32At(image, kOffsetHeaderSize);
  if (header_bytes < kFixedHeaderBytes + 4 || header_bytes > image.size()) {
    return;
  }
  writeU32At(image, header_bytes - 4, crc32c(image.first(header_bytes - 4)));
  const std::uint32_t frames = readU32At(image, 20);
  const int bins = image[28] | (image[29] << 8);
  const int ground_bins = image[30] | (image[31] << 8);
  const std::uint32_t per_block = readU32At(image, 36);
  if (per_block == 0) {
    return;
  }
  const std::size_t record_bytes = routeRecordBytes(bins, ground_bins);
  std::size_t offset = header_bytes;
  for (std::uint64_t first = 0; first < frames; first += per_block) {
    const std::uint64_t n = std::min<std::uint64_t>(per_block, frames - first);
    const std::uint64_t block_bytes = kBlockOverheadBytes + n * record_bytes;
    if (block_bytes > image.size() - offset) {
      return;
    }
    writeU32At(image, offset + block_bytes - 4,
               crc32c(image.subspan(offset, static_cast<std::size_t>(block_bytes) - 4)));
    offset += static_cast<std::size_t>(block_bytes);
  }
  if ((readU32At(image, 16) & kFlagStartView) != 0 &&
      image.size() - offset >= kRouteStartViewBytes) {
    writeU32At(image, offset + kRouteStartViewBytes - 4,
               crc32c(image.subspan(offset, kRouteStartViewBytes - 4)));
  }
}

}  // namespace divsnav::daemon
