#pragma once
// Internal to divsnav_log: the JSON encoding of flight records (flight_log_json.cpp).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "divsnav/log/flight_log.h"

namespace divsnav::log {

/// \brief A reusable libturbojpeg compressor for mono8 thumbnails (its handle made on first
/// use, destroyed with it). One thread.
class JpegEncoder {
 public:
  JpegEncoder() = default;
  ~JpegEncoder();
  JpegEncoder(const JpegEncoder&) = delete;
  JpegEncoder& operator=(const JpegEncoder&) = delete;
  /// \brief Compresses \a pixels (width × height, packed mono8) at \a quality (1 … 100) and
  /// returns the JPEG file as base64. \return false when libturbojpeg failed.
  [[nodiscard]] bool encode(const std::uint8_t* pixels, int width, int height, int quality,
                            std::string& base64_out);

 private:
  void* handle_ = nullptr;  // tjhandle
};

/// \brief Decodes one record (header and payload) and writes its JSON message into \a json.
/// \return false when it does not decode (unknown type, sizes that disagree).
[[nodiscard]] bool encodeRecord(std::span<const std::byte> record, JpegEncoder& jpeg,
                                RecordType& type, std::int64_t& timestamp_ns, std::string& json);

}  // namespace divsnav::log
