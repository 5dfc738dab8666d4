#pragma once

// Sequence folders (DESIGN.md §4), the offline input of divs-eval and what divs-sim saves:
// a directory of frames *.png | *.jpg | *.pgm in name order, with an optional odometry.csv
// (header frame,t,distance,x,y,theta; seconds, metres, radians; one row per frame, in order).
// One reader and one writer, so every tool names frames and formats the CSV the same way.

#include <cstddef>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "divsnav/core/image_view.h"

namespace divsnav::common {

/// \brief The odometry file of a sequence folder.
inline constexpr std::string_view kOdometryFileName = "odometry.csv";
/// \brief Its first line.
inline constexpr std::string_view kOdometryHeader = "frame,t,distance,x,y,theta";

/// \brief One odometry.csv row: where the robot was when a frame was captured.
struct OdometryRow {
  std::string frame;        ///< the frame's file name (or its index in name order, as read)
  double time_s = 0.0;      ///< capture time, seconds
  double distance_m = 0.0;  ///< travelled distance, metres, non-decreasing
  double x_m = 0.0;         ///< odometry pose, metres
  double y_m = 0.0;         ///< odometry pose, metres
  double theta_rad = 0.0;   ///< odometry heading, radians
};

/// \brief True for a frame file name: extension .png, .jpg, .jpeg or .pgm, any case.
[[nodiscard]] bool isFrameFile(const std::filesystem::path& path);

/// \brief Parses the text of an odometry.csv (named \a source in messages). Every number is
/// finite; distance and time never decrease.
/// \param[out] rows the rows, in order.
/// \param[out] error one line "source:LINE: what is wrong" when false is returned.
[[nodiscard]] bool parseOdometryCsv(std::string_view text, const std::string& source,
                                    std::vector<OdometryRow>& rows, std::string* error);

/// \brief The text of an odometry.csv holding \a rows: the header, then one line per row,
/// numbers in the shortest form that reads back to the same double.
[[nodiscard]] std::string formatOdometryCsv(const std::vector<OdometryRow>& rows);

/// \brief Decodes the frame at \a path as 8-bit gray (BT.601 luma for colour images).
/// \param[out] error one line naming the file when the result is empty.
[[nodiscard]] std::optional<cv::Mat> readGrayFrame(const std::filesystem::path& path,
                                                   std::string* error);

/// \brief A sequence folder, listed and its odometry read; frames are decoded on demand.
///
/// States: closed → open() → open. A failed open() leaves the reader closed (empty). Not
/// real-time safe (directory listing, file I/O, allocation).
class SequenceReader {
 public:
  /// \brief Lists the frames of \a folder in name order and reads its odometry.csv if present,
  /// which must have one row per frame naming it (by file name or index).
  /// \param[out] error one line saying what is wrong (with file:line for odometry.csv).
  [[nodiscard]] bool open(const std::filesystem::path& folder, std::string* error);

  [[nodiscard]] const std::filesystem::path& folder() const { return folder_; }
  /// \brief The frame files, in name order.
  [[nodiscard]] const std::vector<std::filesystem::path>& frames() const { return frames_; }
  /// \brief One row per frame, or empty when the folder has no odometry.csv.
  [[nodiscard]] const std::vector<OdometryRow>& odometry() const { return odometry_; }
  [[nodiscard]] bool hasOdometry() const { return !odometry_.empty(); }
  [[nodiscard]] std::size_t size() const { return frames_.size(); }

  /// \brief Decodes frame \a index (< size()) as 8-bit gray; see readGrayFrame().
  [[nodiscard]] std::optional<cv::Mat> readGray(std::size_t index, std::string* error) const;

 private:
  std::filesystem::path folder_;
  std::vector<std::filesystem::path> frames_;
  std::vector<OdometryRow> odometry_;
};

/// \brief Writes a sequence folder: frames named frame_000000.png, frame_000001.png, … as they
/// come, and odometry.csv at close().
///
/// States: closed → open() → open (write() any number of times) → close() → closed. The CSV
/// is written last and atomically (common::writeFileAtomically), so a folder whose
/// odometry.csv exists names only complete frames. Destroying an open writer closes it (an
/// error is then lost: call close() to see it). Not real-time safe (encoding, disk I/O): the
/// daemon runs it on its recorder thread, the simulator in its loop.
class SequenceWriter {
 public:
  SequenceWriter() = default;
  ~SequenceWriter();
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;
  SequenceWriter(SequenceWriter&&) = delete;
  SequenceWriter& operator=(SequenceWriter&&) = delete;

  /// \brief Creates \a folder if needed. A sequence written there before in this naming scheme
  /// (frame_NNNNNN.png and odometry.csv) is replaced; a folder holding other frames is refused
  /// rather than mixed with.
  /// \param[out] error one line when false is returned.
  [[nodiscard]] bool open(const std::filesystem::path& folder, std::string* error);

  /// \brief Appends 8-bit gray \a gray (CV_8UC1) as the next frame, with its odometry (the
  /// row's frame name is ignored: the writer names the frame). Requires isOpen().
  /// \param[out] error one line when false is returned.
  [[nodiscard]] bool write(const cv::Mat& gray, const OdometryRow& odometry, std::string* error);
  /// \brief write() for a borrowed 8-bit gray view (a camera frame).
  [[nodiscard]] bool write(const core::ImageView& gray, const OdometryRow& odometry,
                           std::string* error);

  /// \brief Writes odometry.csv and closes. Requires isOpen().
  /// \param[out] error one line when false is returned; may be null.
  [[nodiscard]] bool close(std::string* error);

  [[nodiscard]] bool isOpen() const { return open_; }
  /// \brief Frames written since open().
  [[nodiscard]] std::size_t frameCount() const { return rows_.size(); }
  /// \brief The file name the writer gives frame \a index: frame_%06zu.png.
  [[nodiscard]] static std::string frameName(std::size_t index);

 private:
  std::filesystem::path folder_;
  std::vector<OdometryRow> rows_;
  bool open_ = false;
};

}  // namespace divsnav::common
