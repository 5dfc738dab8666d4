#include "mcap_format.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <limits>

namespace divsnav::log::mcap {

std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t size) {
  const auto* p = static_cast<const Bytef*>(data);
  uLong value = crc;
  // zlib takes a uInt length: feed it in pieces below 4 GiB.
  while (size > 0) {
    const std::size_t n = std::min<std::size_t>(size, std::numeric_limits<uInt>::max() / 2);
    value = ::crc32(value, p, static_cast<uInt>(n));
    p += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(value);
}

std::string systemReason(int error_number) {
  char buffer[256];
  // GNU strerror_r (g++ defines _GNU_SOURCE): returns the message, in buffer or static.
  return ::strerror_r(error_number, buffer, sizeof buffer);
}

}  // namespace divsnav::log::mcap
