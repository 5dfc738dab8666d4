#include "sequence.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

namespace divsnav::eval {
namespace fs = std::filesystem;
namespace {

bool isFrameFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm";
}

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

}  // namespace

bool parseOdometryCsv(const std::string& text, const std::string& source,
                      std::vector<OdometryRow>& rows, std::string& error) {
  rows.clear();
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || trim(line) != "frame,t,distance,x,y,theta") {
    error = source + ":1: header must be 'frame,t,distance,x,y,theta'";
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
      error = where + "expected 6 fields, found " + std::to_string(fields.size());
      return false;
    }
    OdometryRow row;
    row.frame = trim(fields[0]);
    double* targets[] = {&row.time_s, &row.distance_m, &row.x_m, &row.y_m, &row.theta_rad};
    const char* names[] = {"t", "distance", "x", "y", "theta"};
    for (std::size_t i = 0; i < 5; ++i) {
      if (!parseDouble(fields[i + 1], *targets[i])) {
        error = where + names[i] + " '" + trim(fields[i + 1]) + "' is not a number";
        return false;
      }
    }
    if (!rows.empty() && row.distance_m < rows.back().distance_m) {
      error = where + "distance decreases (travelled distance must be non-decreasing)";
      return false;
    }
    if (!rows.empty() && row.time_s < rows.back().time_s) {
      error = where + "time decreases";
      return false;
    }
    rows.push_back(row);
  }
  return true;
}

std::optional<Sequence> openSequence(const fs::path& folder, std::string& error) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    error = folder.string() + ": not a sequence folder (no such directory)";
    return std::nullopt;
  }
  Sequence sequence;
  sequence.folder = folder;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file() && isFrameFile(entry.path())) {
      sequence.frames.push_back(entry.path());
    }
  }
  if (ec) {
    error = folder.string() + ": cannot list the folder: " + ec.message();
    return std::nullopt;
  }
  std::sort(sequence.frames.begin(), sequence.frames.end());
  if (sequence.frames.empty()) {
    error = folder.string() + ": no frames (*.png, *.jpg, *.pgm) in the folder";
    return std::nullopt;
  }

  const fs::path csv = folder / "odometry.csv";
  if (!fs::exists(csv, ec)) {
    return sequence;
  }
  std::ifstream in(csv);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) {
    error = csv.string() + ": cannot be read";
    return std::nullopt;
  }
  if (!parseOdometryCsv(text.str(), csv.string(), sequence.odometry, error)) {
    return std::nullopt;
  }
  if (sequence.odometry.size() != sequence.frames.size()) {
    error = csv.string() + ": " + std::to_string(sequence.odometry.size()) + " rows for " +
            std::to_string(sequence.frames.size()) + " frames (one row per frame, in order)";
    return std::nullopt;
  }
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
    const std::string& name = sequence.odometry[i].frame;
    if (name != sequence.frames[i].filename().string() && name != std::to_string(i)) {
      error = csv.string() + ":" + std::to_string(i + 2) + ": frame '" + name +
              "' is not the folder's frame " + std::to_string(i) + " (" +
              sequence.frames[i].filename().string() + ")";
      return std::nullopt;
    }
  }
  return sequence;
}

std::optional<cv::Mat> readGrayFrame(const fs::path& path, std::string& error) {
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception&) {
    image.release();
  }
  if (image.empty() || image.type() != CV_8UC1) {
    error = path.string() + ": unreadable image (not a valid PNG, JPEG or PGM)";
    return std::nullopt;
  }
  return image;
}

bool SequenceWriter::open(const fs::path& folder, std::string& error) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) {
    error = folder.string() + ": cannot create: " + ec.message();
    return false;
  }
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (isFrameFile(entry.path())) {
      error = folder.string() + ": already holds frames; refusing to mix sequences";
      return false;
    }
  }
  folder_ = folder;
  rows_.clear();
  return true;
}

bool SequenceWriter::append(const cv::Mat& gray, const OdometryRow& odometry, std::string& error) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06zu.png", rows_.size());
  const fs::path path = folder_ / name;
  if (!cv::imwrite(path.string(), gray)) {
    error = path.string() + ": cannot write";
    return false;
  }
  OdometryRow row = odometry;
  row.frame = name;
  rows_.push_back(row);
  return true;
}

bool SequenceWriter::close(std::string& error) {
  const fs::path csv = folder_ / "odometry.csv";
  std::ofstream out(csv);
  out << "frame,t,distance,x,y,theta\n";
  out.precision(9);
  for (const auto& r : rows_) {
    out << r.frame << ',' << r.time_s << ',' << r.distance_m << ',' << r.x_m << ',' << r.y_m << ','
        << r.theta_rad << '\n';
  }
  out.close();
  if (!out) {
    error = csv.string() + ": cannot write";
    return false;
  }
  return true;
}

}  // namespace divsnav::eval
