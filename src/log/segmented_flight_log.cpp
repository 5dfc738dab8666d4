#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <ctime>
#include <string>
#include <system_error>

#include "divsnav/log/flight_log.h"
#include "divsnav/log/mcap_reader.h"

namespace divsnav::log {
namespace fs = std::filesystem;

namespace {

constexpr std::string_view kPrefix = "divsd-";
constexpr std::string_view kFinalized = ".mcap";
constexpr std::string_view kOpen = ".mcap.open";

// "divsd-00000042-20261221T201500.mcap" → 42; nullopt for any other name.
std::optional<std::uint64_t> segmentNumber(const fs::path& path, std::string_view suffix) {
  const std::string name = path.filename().string();
  if (!name.starts_with(kPrefix) || !name.ends_with(suffix) ||
      name.size() < kPrefix.size() + 8 + suffix.size()) {
    return std::nullopt;
  }
  std::uint64_t n = 0;
  const char* first = name.data() + kPrefix.size();
  const auto [end, ec] = std::from_chars(first, first + 8, n);
  if (ec != std::errc() || end != first + 8) {
    return std::nullopt;
  }
  return n;
}

// fsync of a directory (its entries: a rename), best effort.
void syncDirectory(const fs::path& dir) {
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic for its mode.
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    (void)::fsync(fd);
    (void)::close(fd);
  }
}

}  // namespace

std::string utcFileStamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  (void)std::strftime(buffer, sizeof buffer, "%Y%m%dT%H%M%SZ", &tm);
  return buffer;
}

struct SegmentedFlightLog::State {
  SegmentedFlightLogOptions options;
  FlightLogMetadata metadata;
  bool opened = false;
  FlightLogFile file;
  fs::path open_path;  // the open segment ("" : none)
  std::int64_t segment_opened_ns = 0;
  std::uint64_t next_number = 0;
  std::int64_t retry_at_ns = 0;  // after a failure: no segment before then
  bool run_active = false;
  fs::file_time_type run_start{};
  std::int64_t last_prune_ns = 0;
  std::uint64_t finalized_bytes = 0;  // as the last prune() found them
  FlightLogStatus status;

  void fail(std::string error, std::int64_t now_ns) {
    (void)file.close();  // unfinalized: useless to a reader, so it goes
    std::error_code ec;
    fs::remove(open_path, ec);
    open_path.clear();
    status.writing = false;
    status.error = std::move(error);
    retry_at_ns = now_ns + options.retry_ns;
  }

  bool openSegment(std::int64_t now_ns) {
    // Eight digits, zero-padded (%08llu of the number modulo 10^8).
    std::string number = std::to_string(next_number % 100'000'000);
    number.insert(0, 8 - number.size(), '0');
    const std::string stem = std::string(kPrefix) + number + "-" + utcFileStamp();
    open_path = options.directory / (stem + std::string(kOpen));
    ++next_number;
    segment_opened_ns = now_ns;
    if (auto e = file.open(open_path, metadata, options.writer)) {
      fail(*e, now_ns);
      return false;
    }
    status.writing = true;  // the error stays until a segment is finalized: proof of a disk again
    return true;
  }

  void finalizeSegment(std::int64_t now_ns) {
    if (open_path.empty()) {
      return;
    }
    if (auto e = file.close()) {
      fail(*e, now_ns);
      return;
    }
    fs::path final_path = open_path;
    final_path.replace_extension();  // drop ".open"
    std::error_code ec;
    fs::rename(open_path, final_path, ec);
    if (ec) {
      fail("cannot rename " + open_path.string() + ": " + ec.message(), now_ns);
      return;
    }
    syncDirectory(options.directory);  // the rename survives a power loss too
    open_path.clear();
    status.writing = false;
    status.error.clear();
    prune(now_ns);
  }

  [[nodiscard]] std::vector<fs::path> finalized() const {
    std::vector<fs::path> out;
    std::error_code ec;
    for (fs::directory_iterator it(options.directory, ec), end; !ec && it != end;
         it.increment(ec)) {
      if (segmentNumber(it->path(), kFinalized)) {
        out.push_back(it->path());
      }
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  void prune(std::int64_t now_ns) {
    last_prune_ns = now_ns;
    std::vector<fs::path> segments = finalized();
    std::uint64_t total = open_path.empty() ? 0 : file.bytesWritten();
    std::vector<std::uint64_t> sizes;
    for (const fs::path& p : segments) {
      std::error_code ec;
      const std::uintmax_t size = fs::file_size(p, ec);
      sizes.push_back(ec ? 0 : size);
      total += sizes.back();
    }
    const auto now = fs::file_time_type::clock::now();
    const auto keep = std::chrono::nanoseconds(options.keep_ns);
    std::uint64_t kept = 0;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      std::error_code ec;
      const fs::file_time_type written = fs::last_write_time(segments[i], ec);
      const bool in_run = run_active && !ec && written >= run_start;
      const bool too_old = !ec && now - written > keep && !in_run;
      if (total > options.quota_bytes || too_old) {
        if (fs::remove(segments[i], ec)) {
          total -= sizes[i];
          continue;
        }
      }
      ++kept;
    }
    status.segments = kept;
    finalized_bytes = total - (open_path.empty() ? 0 : file.bytesWritten());
  }
};

SegmentedFlightLog::SegmentedFlightLog() : state_(std::make_unique<State>()) {}

SegmentedFlightLog::~SegmentedFlightLog() {
  close();
}

std::optional<std::string> SegmentedFlightLog::open(const SegmentedFlightLogOptions& options,
                                                    FlightLogMetadata metadata,
                                                    std::int64_t now_ns) {
  State& s = *state_;
  close();
  if (options.segment_duration_ns <= 0 || options.segment_max_bytes == 0 || options.keep_ns <= 0 ||
      options.quota_bytes == 0 || options.retry_ns <= 0) {
    return std::string("flight log: every duration and size must be positive");
  }
  std::error_code ec;
  fs::create_directories(options.directory, ec);
  if (ec || !fs::is_directory(options.directory, ec)) {
    return "flight log: cannot use the directory " + options.directory.string() + ": " +
           (ec ? ec.message() : std::string("not a directory"));
  }
  s.options = options;
  s.metadata = std::move(metadata);
  s.status = FlightLogStatus{};
  s.next_number = 0;
  for (fs::directory_iterator it(options.directory, ec), end; !ec && it != end; it.increment(ec)) {
    if (const auto crashed = segmentNumber(it->path(), kOpen)) {
      // A crash's open segment. Complete (the crash came between its footer and its rename):
      // it is a finalized segment. Otherwise (no footer) no reader would take it: it goes.
      std::error_code file_ec;
      McapReader reader;
      McapReaderOptions quick;
      quick.verify_data_section_crc = false;
      if (!reader.open(it->path(), quick)) {
        fs::path final_path = it->path();
        final_path.replace_extension();
        fs::rename(it->path(), final_path, file_ec);
        s.next_number = std::max(s.next_number, *crashed + 1);
      } else {
        fs::remove(it->path(), file_ec);
      }
    } else if (const auto n = segmentNumber(it->path(), kFinalized)) {
      s.next_number = std::max(s.next_number, *n + 1);
    }
  }
  s.opened = true;
  s.retry_at_ns = now_ns;
  s.prune(now_ns);
  return std::nullopt;
}

void SegmentedFlightLog::write(std::span<const std::byte> record, std::int64_t now_ns) {
  State& s = *state_;
  if (!s.opened) {
    return;
  }
  tick(now_ns);
  if (s.open_path.empty()) {
    if (now_ns < s.retry_at_ns || !s.openSegment(now_ns)) {
      ++s.status.lost_records;
      return;
    }
  }
  if (auto e = s.file.write(record)) {
    s.fail(*e, now_ns);
    ++s.status.lost_records;
    return;
  }
  ++s.status.messages;
  if (s.file.bytesWritten() >= s.options.segment_max_bytes) {
    s.finalizeSegment(now_ns);
  }
}

void SegmentedFlightLog::setMetadata(const std::string& name, const McapStringMap& metadata,
                                     std::int64_t now_ns) {
  State& s = *state_;
  const auto same = [&name](const auto& entry) { return entry.first == name; };
  const auto it = std::find_if(s.metadata.begin(), s.metadata.end(), same);
  if (it != s.metadata.end()) {
    it->second = metadata;
  } else {
    s.metadata.emplace_back(name, metadata);
  }
  if (s.opened && !s.open_path.empty()) {
    if (auto e = s.file.addMetadata(name, metadata)) {
      s.fail(*e, now_ns);
    }
  }
}

void SegmentedFlightLog::tick(std::int64_t now_ns) {
  State& s = *state_;
  if (!s.opened) {
    return;
  }
  if (!s.open_path.empty() && now_ns - s.segment_opened_ns >= s.options.segment_duration_ns) {
    s.finalizeSegment(now_ns);
  } else if (now_ns - s.last_prune_ns >= 10'000'000'000) {
    s.prune(now_ns);
  }
}

std::vector<fs::path> SegmentedFlightLog::finalize(std::int64_t now_ns) {
  State& s = *state_;
  if (s.opened) {
    s.finalizeSegment(now_ns);
  }
  return s.finalized();
}

void SegmentedFlightLog::markRunStart() {
  state_->run_active = true;
  state_->run_start = fs::file_time_type::clock::now();
}

void SegmentedFlightLog::markRunEnd() {
  state_->run_active = false;
}

void SegmentedFlightLog::close() {
  State& s = *state_;
  if (s.opened) {
    s.finalizeSegment(s.segment_opened_ns);
    s.opened = false;
  }
}

FlightLogStatus SegmentedFlightLog::status() const {
  FlightLogStatus out = state_->status;
  out.bytes =
      state_->finalized_bytes + (state_->open_path.empty() ? 0 : state_->file.bytesWritten());
  return out;
}

std::vector<fs::path> SegmentedFlightLog::segments() const {
  return state_->finalized();
}

}  // namespace divsnav::log
