#include "divsnav/log/flight_record.h"

namespace divsnav::log {

std::span<std::byte> FlightRecordQueue::reserve(RecordType type, std::int64_t timestamp_ns,
                                                std::size_t payload_bytes) noexcept {
  const std::span<std::byte> out = ring_.tryReserve(sizeof(RecordHeader) + payload_bytes);
  if (out.empty()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return {};
  }
  RecordHeader header;
  header.type = type;
  header.payload_bytes = static_cast<std::uint32_t>(payload_bytes);
  header.timestamp_ns = timestamp_ns;
  std::memcpy(out.data(), &header, sizeof(RecordHeader));
  return out.subspan(sizeof(RecordHeader));
}

bool FlightRecordQueue::pushThumbnail(std::int64_t timestamp_ns, ImageRecord head,
                                      const core::ImageView& frame, int step) noexcept {
  if (!frame.valid() || step < 1) {
    return false;
  }
  const int width = (frame.width + step - 1) / step;
  const int height = (frame.height + step - 1) / step;
  head.width_px = static_cast<std::uint16_t>(width);
  head.height_px = static_cast<std::uint16_t>(height);
  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::span<std::byte> out =
      reserve(RecordType::kFrameThumbnail, timestamp_ns, sizeof(ImageRecord) + pixels);
  if (out.empty()) {
    return false;
  }
  std::memcpy(out.data(), &head, sizeof(ImageRecord));
  auto* dst = reinterpret_cast<std::uint8_t*>(out.data() + sizeof(ImageRecord));
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* row = frame.data + static_cast<std::ptrdiff_t>(y) * step *
                                               static_cast<std::ptrdiff_t>(frame.stride_bytes);
    for (int x = 0; x < width; ++x) {
      *dst++ = row[static_cast<std::ptrdiff_t>(x) * step];
    }
  }
  ring_.commit();
  return true;
}

}  // namespace divsnav::log
