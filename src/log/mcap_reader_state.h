#pragma once

// McapReader's internals, shared by the reader (open(): the checks, the data section's scan, the
// summary) and its message iterator (decoding chunks, ordering messages). Internal to
// divsnav_log.

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "divsnav/log/mcap_reader.h"
#include "mcap_format.h"

namespace divsnav::log {
namespace mcap {

/// What open() reads at a time when it checks the data section's CRC.
inline constexpr std::size_t kCrcBlockBytes = std::size_t{1} << 20;

/// A stretch of the data section that holds messages: one Chunk record, or a run of Schema,
/// Channel and Message records outside chunks ("loose").
struct Unit {
  bool chunk = false;
  std::uint64_t offset = 0;  ///< the chunk record's, or the run's first record's
  std::uint64_t length = 0;  ///< the whole chunk record, or the whole run
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::size_t file_order = 0;
  bool has_messages = false;  ///< of a loose run (a chunk's times say it themselves)
};

/// Schema and Channel record contents; nullopt when malformed.
[[nodiscard]] std::optional<McapSchema> decodeSchema(std::span<const std::uint8_t> content);
[[nodiscard]] std::optional<McapChannel> decodeChannel(std::span<const std::uint8_t> content);

/// An open file descriptor, closed on destruction.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    std::swap(fd_, other.fd_);
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace mcap

/// An open file: what open() found in it, and positioned reads of it.
struct McapReader::State {
  std::filesystem::path path;
  mcap::Fd fd;
  std::uint64_t size = 0;
  std::string profile;
  std::string library;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::optional<McapStatistics> statistics;
  std::vector<McapMetadata> metadata;
  std::vector<mcap::Unit> units;
  std::size_t chunk_count = 0;

  [[nodiscard]] std::string problem(const std::string& what) const {
    return path.string() + ": " + what;
  }

  /// Reads \a n bytes at \a at into \a out (resized); a short read is a truncated file.
  std::optional<std::string> readAt(std::uint64_t at, std::uint64_t n,
                                    std::vector<std::uint8_t>& out) const {
    if (at > size || n > size - at) {
      return problem("a record at byte " + std::to_string(at) + " runs past the end of the " +
                     std::to_string(size) + "-byte file (damaged)");
    }
    out.resize(static_cast<std::size_t>(n));
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t got =
          ::pread(fd.get(), out.data() + done, out.size() - done, static_cast<off_t>(at + done));
      if (got < 0) {
        if (errno == EINTR) {
          continue;
        }
        return problem("cannot read: " + mcap::systemReason(errno));
      }
      if (got == 0) {
        return problem("the file ended while it was read (truncated)");
      }
      done += static_cast<std::size_t>(got);
    }
    return std::nullopt;
  }

  std::optional<std::string> crcOf(std::uint64_t from, std::uint64_t to, std::uint32_t& crc,
                                   std::vector<std::uint8_t>& block) const {
    for (std::uint64_t at = from; at < to;) {
      const std::uint64_t n = std::min<std::uint64_t>(mcap::kCrcBlockBytes, to - at);
      if (auto error = readAt(at, n, block)) {
        return error;
      }
      crc = mcap::crc32(crc, block.data(), block.size());
      at += n;
    }
    return std::nullopt;
  }

  std::optional<std::string> open(const McapReaderOptions& options);
  std::optional<std::string> scanDataSection(std::uint64_t from, std::uint64_t limit,
                                             std::uint64_t& data_end_offset,
                                             std::uint32_t& data_crc);
  std::optional<std::string> readSummary(std::uint64_t summary_start, std::uint64_t footer_offset,
                                         std::uint32_t summary_crc);
};

}  // namespace divsnav::log
