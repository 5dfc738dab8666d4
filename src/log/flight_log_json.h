#pragma once
// Internal to divsnav_log: the JSON encoding of flight records (flight_log_json.cpp).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "divsnav/log/flight_log.h"
#include "divsnav/log/jpeg_encoder.h"

namespace divsnav::log {

/// \brief Decodes one record (header and payload) and writes its JSON message into \a json.
/// \return false when it does not decode (unknown type, sizes that disagree).
[[nodiscard]] bool encodeRecord(std::span<const std::byte> record, JpegEncoder& jpeg,
                                RecordType& type, std::int64_t& timestamp_ns, std::string& json);

}  // namespace divsnav::log
