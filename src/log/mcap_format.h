#pragma once

// The MCAP format's constants and its little-endian primitives (the specification's
// "Serialization" section), shared by the writer and the reader. Internal to divsnav_log.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace divsnav::log::mcap {

/// The leading and trailing magic: 0x89 "MCAP" '0' (major version 0) "\r\n".
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

/// Record opcodes.
enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// opcode (1) + content length (8).
inline constexpr std::size_t kRecordPrefixBytes = 9;
/// The Footer's content: summary_start, summary_offset_start, summary_crc.
inline constexpr std::size_t kFooterContentBytes = 8 + 8 + 4;
/// The whole Footer record.
inline constexpr std::size_t kFooterRecordBytes = kRecordPrefixBytes + kFooterContentBytes;
/// The whole DataEnd record (data_section_crc).
inline constexpr std::size_t kDataEndRecordBytes = kRecordPrefixBytes + 4;
/// A Message record's content before its data: channel_id, sequence, log_time, publish_time.
inline constexpr std::size_t kMessageFixedBytes = 2 + 4 + 8 + 8;

/// Appends little-endian fields to a byte buffer (which it does not own).
class Encoder {
 public:
  explicit Encoder(std::vector<std::uint8_t>& out) : out_(out) {}

  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    out_.insert(out_.end(), p, p + size);
  }
  /// uint32 length + the bytes.
  void string(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    bytes(s.data(), s.size());
  }
  /// Starts a record: the opcode and a placeholder length; returns where the content starts.
  std::size_t beginRecord(std::uint8_t opcode) {
    u8(opcode);
    u64(0);
    return out_.size();
  }
  /// Fills in the length of the record whose content starts at \a content_start.
  void endRecord(std::size_t content_start) {
    patch64(content_start - 8, out_.size() - content_start);
  }
  /// Starts a uint32-length-prefixed group (a map, an array); returns where its bytes start.
  std::size_t beginPrefixed32() {
    u32(0);
    return out_.size();
  }
  void endPrefixed32(std::size_t start) {
    const auto n = static_cast<std::uint32_t>(out_.size() - start);
    for (int i = 0; i < 4; ++i) {
      out_[start - 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (8 * i));
    }
  }
  void patch64(std::size_t at, std::uint64_t v) {
    for (std::size_t i = 0; i < 8; ++i) {
      out_[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
    }
  }
  [[nodiscard]] std::size_t size() const { return out_.size(); }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
  }
  std::vector<std::uint8_t>& out_;
};

/// Reads little-endian fields from a byte span; any read past the end sets failed() and yields
/// zeros / empty values from then on.
class Decoder {
 public:
  explicit Decoder(std::span<const std::uint8_t> in) : in_(in) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  /// The next \a n bytes (empty and failed when fewer remain).
  std::span<const std::uint8_t> bytes(std::uint64_t n) {
    if (failed_ || n > remaining()) {
      failed_ = true;
      return {};
    }
    auto out = in_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return out;
  }
  std::string string() {
    const auto n = u32();
    const auto b = bytes(n);
    return {reinterpret_cast<const char*>(b.data()), b.size()};
  }
  /// A uint32-length-prefixed group's bytes, to decode with a Decoder of their own.
  std::span<const std::uint8_t> prefixed32() { return bytes(u32()); }
  [[nodiscard]] std::size_t remaining() const { return in_.size() - pos_; }
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] bool failed() const { return failed_; }

 private:
  std::uint64_t le(std::size_t n) {
    if (failed_ || n > remaining()) {
      failed_ = true;
      return 0;
    }
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) {
      v |= std::uint64_t{in_[pos_ + i]} << (8 * i);
    }
    pos_ += n;
    return v;
  }
  std::span<const std::uint8_t> in_;
  std::size_t pos_ = 0;
  bool failed_ = false;
};

/// zlib's CRC-32 of \a data continuing from \a crc (0 to start).
[[nodiscard]] std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t size);

/// The system's reason for \a error_number (thread-safe).
[[nodiscard]] std::string systemReason(int error_number);

}  // namespace divsnav::log::mcap
