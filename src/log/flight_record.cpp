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
  header.timestamp_ns = timestamp_ns + time_offset_ns_;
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

bool FlightRecordQueue::pushChangeImage(std::int64_t timestamp_ns, ChangeImageRecord head,
                                        const ChangeImageView& image) noexcept {
  const std::size_t pixels =
      static_cast<std::size_t>(image.width_px) * static_cast<std::size_t>(image.height_px);
  if (pixels == 0 || image.counts.size() != pixels || image.window_frames < 1) {
    return false;
  }
  head.width_px = static_cast<std::uint16_t>(image.width_px);
  head.height_px = static_cast<std::uint16_t>(image.height_px);
  head.window_frames = static_cast<std::uint16_t>(image.window_frames);
  const std::span<std::byte> out =
      reserve(RecordType::kChangeImage, timestamp_ns, sizeof(ChangeImageRecord) + pixels);
  if (out.empty()) {
    return false;
  }
  std::memcpy(out.data(), &head, sizeof(ChangeImageRecord));
  std::memcpy(out.data() + sizeof(ChangeImageRecord), image.counts.data(), pixels);
  ring_.commit();
  return true;
}

namespace {
bool changeImageDue(const FrameLogging& logging, std::uint64_t selection_index) {
  return logging.change_image_every > 0 &&
         selection_index % static_cast<std::uint64_t>(logging.change_image_every) == 0;
}
}  // namespace

void FlightRecordQueue::pushTeachFrame(std::int64_t timestamp_ns, std::uint64_t sequence,
                                       std::uint64_t selection_index, std::int64_t teach_index,
                                       double distance_m, const core::ImageView& image,
                                       std::span<const float> change_vector,
                                       const ChangeImageView& change_image) noexcept {
  ImageRecord head;
  head.sequence = sequence;
  head.phase = RecordPhase::kTeach;
  head.distance_m = distance_m;
  (void)pushThumbnail(timestamp_ns, head, image, frame_logging_.thumbnail_step);
  if (!change_vector.empty() && teach_index >= 0) {
    VectorRecord vector;
    vector.selection_index = selection_index;
    vector.teach_index = static_cast<std::uint64_t>(teach_index);
    vector.distance_m = distance_m;
    vector.phase = RecordPhase::kTeach;
    (void)pushVector(RecordType::kChangeVector, timestamp_ns, vector, change_vector);
    if (changeImageDue(frame_logging_, selection_index)) {
      ChangeImageRecord c;
      c.selection_index = selection_index;
      c.teach_index = teach_index;
      c.sequence = sequence;
      c.phase = RecordPhase::kTeach;
      c.distance_m = distance_m;
      (void)pushChangeImage(timestamp_ns, c, change_image);
    }
  }
}

void FlightRecordQueue::pushReplayFrame(const msg::DriftEstimate& estimate, std::uint64_t sequence,
                                        const core::ImageView& image,
                                        std::span<const float> change_vector,
                                        std::span<const double> shift_vector,
                                        std::span<const float> floor_vector,
                                        const ChangeImageView& change_image) noexcept {
  if (estimate.use == msg::FrameUse::kNotRunning) {
    return;
  }
  (void)push(estimate);
  if (estimate.use == msg::FrameUse::kSkipped || estimate.use == msg::FrameUse::kRefused) {
    return;
  }
  ImageRecord head;
  head.sequence = sequence;
  head.phase = RecordPhase::kReplay;
  head.distance_m = estimate.distance_m;
  (void)pushThumbnail(estimate.timestamp_ns, head, image, frame_logging_.thumbnail_step);
  if (estimate.use != msg::FrameUse::kPushed || estimate.status == msg::EstimateStatus::kFilling) {
    return;
  }
  VectorRecord vector;
  vector.selection_index = estimate.selection_index;
  vector.teach_index = estimate.teach_index;
  vector.distance_m = estimate.distance_m;
  vector.phase = RecordPhase::kReplay;
  (void)pushVector(RecordType::kChangeVector, estimate.timestamp_ns, vector, change_vector);
  vector.first_index = -static_cast<std::int32_t>(shift_vector.size() / 2);
  (void)pushVector(RecordType::kShiftVector, estimate.timestamp_ns, vector, shift_vector);
  vector.first_index = 0;
  if (estimate.ground_valid && !floor_vector.empty()) {
    (void)pushVector(RecordType::kFloorVector, estimate.timestamp_ns, vector, floor_vector);
  }
  if (changeImageDue(frame_logging_, estimate.selection_index)) {
    ChangeImageRecord c;
    c.selection_index = estimate.selection_index;
    c.teach_index = static_cast<std::int64_t>(estimate.teach_index);
    c.sequence = sequence;
    c.phase = RecordPhase::kReplay;
    c.distance_m = estimate.distance_m;
    (void)pushChangeImage(estimate.timestamp_ns, c, change_image);
  }
}

}  // namespace divsnav::log
