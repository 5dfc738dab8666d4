#include "divsnav/common/sequence_folder.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <system_error>

#include "divsnav/common/atomic_file.h"

namespace divsnav::common {
namespace fs = std::filesystem;
namespace {

bool parseDouble(const std::string& text, double& value) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  while (begin < end && (*begin == ' ' || *begin == '\t')) {
    ++begin;
  }
  while (end > begin && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r')) {
    --end;
  }
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  return ec == std::errc() && ptr == end && begin != end && std::isfinite(value);
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string field;
  while (std::getline(in, field, ',')) {
    fields.push_back(field);
  }
  if (!line.empty() && line.back() == ',') {
    fields.emplace_back();
  }
  return fields;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) {
    s.pop_back();
  }
  while (!s.empty() && s.front() == ' ') {
    s.erase(s.begin());
  }
  return s;
}

void appendNumber(std::string& out, double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

/// frame_ followed by six or more digits and .png: a name SequenceWriter gives.
bool isWriterFrameName(const std::string& name) {
  constexpr std::string_view kPrefix = "frame_";
  constexpr std::string_view kSuffix = ".png";
  if (name.size() < kPrefix.size() + 6 + kSuffix.size() || !name.starts_with(kPrefix) ||
      !name.ends_with(kSuffix)) {
    return false;
  }
  return std::all_of(name.begin() + kPrefix.size(), name.end() - kSuffix.size(),
                     [](unsigned char c) { return std::isdigit(c) != 0; });
}

void setError(std::string* error, std::string message) {
  if (error != nullptr) {
    *error = std::move(message);
  }
}

}  // namespace

bool isFrameFile(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm";
}

bool parseOdometryCsv(std::string_view text, const std::string& source,
                      std::vector<OdometryRow>& rows, std::string* error) {
  rows.clear();
  std::istringstream in{std::string(text)};
  std::string line;
  if (!std::getline(in, line) || trim(line) != kOdometryHeader) {
    setError(error, source + ":1: header must be '" + std::string(kOdometryHeader) + "'");
    return false;
  }
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (trim(line).empty()) {
      continue;
    }
    const auto fields = splitCsv(line);
    const std::string where = source + ":" + std::to_string(line_number) + ": ";
    if (fields.size() != 6) {
      setError(error, where + "expected 6 fields, found " + std::to_string(fields.size()));
      return false;
    }
    OdometryRow row;
    row.frame = trim(fields[0]);
    double* targets[] = {&row.time_s, &row.distance_m, &row.x_m, &row.y_m, &row.theta_rad};
    const char* names[] = {"t", "distance", "x", "y", "theta"};
    for (std::size_t i = 0; i < 5; ++i) {
      if (!parseDouble(fields[i + 1], *targets[i])) {
        setError(error, where + names[i] + " '" + trim(fields[i + 1]) + "' is not a number");
        return false;
      }
    }
    if (!rows.empty() && row.distance_m < rows.back().distance_m) {
      setError(error, where + "distance decreases (travelled distance must be non-decreasing)");
      return false;
    }
    if (!rows.empty() && row.time_s < rows.back().time_s) {
      setError(error, where + "time decreases");
      return false;
    }
    rows.push_back(std::move(row));
  }
  return true;
}

std::string formatOdometryCsv(const std::vector<OdometryRow>& rows) {
  std::string out(kOdometryHeader);
  out += '\n';
  for (const auto& r : rows) {
    out += r.frame;
    for (const double value : {r.time_s, r.distance_m, r.x_m, r.y_m, r.theta_rad}) {
      out += ',';
      appendNumber(out, value);
    }
    out += '\n';
  }
  return out;
}

std::optional<cv::Mat> readGrayFrame(const fs::path& path, std::string* error) {
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception&) {
    image.release();
  }
  if (image.empty() || image.type() != CV_8UC1) {
    setError(error, path.string() + ": unreadable image (not a valid PNG, JPEG or PGM)");
    return std::nullopt;
  }
  return image;
}

// ---- SequenceReader -------------------------------------------------------------------

bool SequenceReader::open(const fs::path& folder, std::string* error) {
  folder_.clear();
  frames_.clear();
  odometry_.clear();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    setError(error, folder.string() + ": not a sequence folder (no such directory)");
    return false;
  }
  std::vector<fs::path> frames;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file() && isFrameFile(entry.path())) {
      frames.push_back(entry.path());
    }
  }
  if (ec) {
    setError(error, folder.string() + ": cannot list the folder: " + ec.message());
    return false;
  }
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) {
    setError(error, folder.string() + ": no frames (*.png, *.jpg, *.pgm) in the folder");
    return false;
  }

  std::vector<OdometryRow> odometry;
  const fs::path csv = folder / kOdometryFileName;
  if (fs::exists(csv, ec)) {
    std::ifstream in(csv);
    std::stringstream text;
    text << in.rdbuf();
    if (!in) {
      setError(error, csv.string() + ": cannot be read");
      return false;
    }
    if (!parseOdometryCsv(text.str(), csv.string(), odometry, error)) {
      return false;
    }
    if (odometry.size() != frames.size()) {
      setError(error, csv.string() + ": " + std::to_string(odometry.size()) + " rows for " +
                          std::to_string(frames.size()) + " frames (one row per frame, in order)");
      return false;
    }
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::string& name = odometry[i].frame;
      if (name != frames[i].filename().string() && name != std::to_string(i)) {
        setError(error, csv.string() + ":" + std::to_string(i + 2) + ": frame '" + name +
                            "' is not the folder's frame " + std::to_string(i) + " (" +
                            frames[i].filename().string() + ")");
        return false;
      }
    }
  }
  folder_ = folder;
  frames_ = std::move(frames);
  odometry_ = std::move(odometry);
  return true;
}

std::optional<cv::Mat> SequenceReader::readGray(std::size_t index, std::string* error) const {
  if (index >= frames_.size()) {
    setError(error, folder_.string() + ": no frame " + std::to_string(index) + " (the folder has " +
                        std::to_string(frames_.size()) + ")");
    return std::nullopt;
  }
  return readGrayFrame(frames_[index], error);
}

// ---- SequenceWriter -------------------------------------------------------------------

SequenceWriter::~SequenceWriter() {
  if (open_) {
    (void)close(nullptr);
  }
}

std::string SequenceWriter::frameName(std::size_t index) {
  // frame_%06zu.png: at least six digits, zero-padded.
  std::string digits = std::to_string(index);
  if (digits.size() < 6) {
    digits.insert(0, 6 - digits.size(), '0');
  }
  return "frame_" + digits + ".png";
}

bool SequenceWriter::open(const fs::path& folder, std::string* error) {
  if (open_) {
    (void)close(nullptr);
  }
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec || !fs::is_directory(folder)) {
    setError(error, folder.string() + ": cannot create the sequence folder: " +
                        (ec ? ec.message() : std::string("not a directory")));
    return false;
  }
  // An earlier sequence in this scheme is replaced; anything else is refused, never deleted.
  std::vector<fs::path> earlier;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!isFrameFile(entry.path())) {
      continue;
    }
    if (!isWriterFrameName(entry.path().filename().string())) {
      setError(error, folder.string() + ": already holds other frames (" +
                          entry.path().filename().string() + "); refusing to mix sequences");
      return false;
    }
    earlier.push_back(entry.path());
  }
  if (ec) {
    setError(error, folder.string() + ": cannot list the folder: " + ec.message());
    return false;
  }
  // The CSV goes first: a folder with a CSV always names complete frames.
  const fs::path csv = folder / kOdometryFileName;
  fs::remove(csv, ec);
  if (ec) {
    setError(error, csv.string() + ": cannot remove the earlier sequence's file: " + ec.message());
    return false;
  }
  for (const fs::path& stale : earlier) {
    fs::remove(stale, ec);
    if (ec) {
      setError(error,
               stale.string() + ": cannot remove the earlier sequence's frame: " + ec.message());
      return false;
    }
  }
  folder_ = folder;
  rows_.clear();
  open_ = true;
  return true;
}

bool SequenceWriter::write(const cv::Mat& gray, const OdometryRow& odometry, std::string* error) {
  if (!open_) {
    setError(error, "sequence writer: write() before open()");
    return false;
  }
  const std::string name = frameName(rows_.size());
  const fs::path path = folder_ / name;
  if (gray.empty() || gray.type() != CV_8UC1) {
    setError(error, path.string() + ": not written: the frame is not 8-bit gray");
    return false;
  }
  // Encoded in memory, then replaced atomically: a crash never leaves half a frame.
  std::vector<std::uint8_t> encoded;
  bool encoded_ok = false;
  try {
    encoded_ok = cv::imencode(".png", gray, encoded);
  } catch (const cv::Exception&) {
    encoded_ok = false;
  }
  if (!encoded_ok) {
    setError(error, path.string() + ": cannot encode the frame");
    return false;
  }
  if (auto failure = writeFileAtomically(path, std::as_bytes(std::span(encoded)))) {
    setError(error, *failure);
    return false;
  }
  OdometryRow row = odometry;
  row.frame = name;
  rows_.push_back(std::move(row));
  return true;
}

bool SequenceWriter::write(const core::ImageView& gray, const OdometryRow& odometry,
                           std::string* error) {
  if (!gray.valid()) {
    setError(error,
             (folder_ / frameName(rows_.size())).string() + ": not written: the frame is empty");
    return false;
  }
  // A header over the borrowed pixels; imwrite only reads them. cv::Mat has no constructor
  // over const data, so the const is cast away for the header only.
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-const-cast): cv::Mat takes void* data.
  const cv::Mat image(gray.height, gray.width, CV_8UC1, const_cast<std::uint8_t*>(gray.data),
                      static_cast<std::size_t>(gray.stride_bytes));
  return write(image, odometry, error);
}

bool SequenceWriter::close(std::string* error) {
  if (!open_) {
    setError(error, "sequence writer: close() before open()");
    return false;
  }
  open_ = false;
  if (auto e = writeFileAtomically(folder_ / kOdometryFileName, formatOdometryCsv(rows_))) {
    setError(error, *e);
    return false;
  }
  return true;
}

}  // namespace divsnav::common
