#pragma once

// Sequence folders (DESIGN.md §4): frames *.png | *.jpg | *.pgm in name order, with an
// optional odometry.csv (header frame,t,distance,x,y,theta; seconds, metres, radians).

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace divsnav::eval {

/// \brief One odometry.csv row: where the robot was when a frame was captured.
struct OdometryRow {
  std::string frame;        ///< frame file name (or its index in name order, as written)
  double time_s = 0.0;      ///< capture time, seconds
  double distance_m = 0.0;  ///< travelled distance, metres, non-decreasing
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

/// \brief A sequence folder, listed but not yet decoded.
struct Sequence {
  std::filesystem::path folder;
  std::vector<std::filesystem::path> frames;  ///< in name order
  std::vector<OdometryRow> odometry;          ///< one per frame, or empty without odometry.csv
  [[nodiscard]] bool hasOdometry() const { return !odometry.empty(); }
};

/// \brief Parses the text of an odometry.csv (named \a source in messages).
/// \param[out] rows the rows, in order.
/// \param[out] error one line "source:line: what is wrong" when false is returned.
[[nodiscard]] bool parseOdometryCsv(const std::string& text, const std::string& source,
                                    std::vector<OdometryRow>& rows, std::string& error);

/// \brief Lists \a folder and reads its odometry.csv.
/// \param[out] error one line saying what is wrong, when the result is empty.
[[nodiscard]] std::optional<Sequence> openSequence(const std::filesystem::path& folder,
                                                   std::string& error);

/// \brief Decodes frame \a path as 8-bit gray (BT.601 luma for colour images).
/// \param[out] error one line when the frame cannot be read.
[[nodiscard]] std::optional<cv::Mat> readGrayFrame(const std::filesystem::path& path,
                                                   std::string& error);

/// \brief Writes \a sequence-style output: frame_NNNNNN.png files and odometry.csv.
/// Used by `divs-eval synth` and by tests that need sequence folders.
class SequenceWriter {
 public:
  /// \brief Creates \a folder (which must not hold frames already).
  [[nodiscard]] bool open(const std::filesystem::path& folder, std::string& error);
  /// \brief Appends a frame with its odometry.
  [[nodiscard]] bool append(const cv::Mat& gray, const OdometryRow& odometry, std::string& error);
  /// \brief Writes odometry.csv.
  [[nodiscard]] bool close(std::string& error);

 private:
  std::filesystem::path folder_;
  std::vector<OdometryRow> rows_;
};

}  // namespace divsnav::eval
