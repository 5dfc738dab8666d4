#pragma once

#include <cstdint>
#include <span>

namespace divsnav::daemon {

/// \brief CRC-32C (Castagnoli, polynomial 0x1EDC6F41 reflected, as iSCSI, ext4 and SCTP use) of
/// \a data, continuing from \a crc (0 for a fresh checksum): crc32c("123456789") = 0xE3069283.
/// Table-driven, no allocation; thread-safe and real-time safe.
[[nodiscard]] std::uint32_t crc32c(std::span<const std::uint8_t> data, std::uint32_t crc = 0);

}  // namespace divsnav::daemon
