#pragma once
// Base64 (RFC 4648, standard alphabet, with padding): how JSON messages carry bytes (a
// foxglove.CompressedImage's JPEG) and how the review report inlines its images. A few lines,
// not worth a dependency.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace divsnav::log {

/// \brief The base64 text of \a size bytes at \a data.
[[nodiscard]] std::string encodeBase64(const std::uint8_t* data, std::size_t size);
/// \brief The bytes of base64 \a text (padded or not); std::nullopt when \a text holds a
/// character outside the alphabet or data after the padding.
[[nodiscard]] std::optional<std::vector<std::uint8_t>> decodeBase64(std::string_view text);

}  // namespace divsnav::log
