// Sequence folders (DESIGN.md §4): what SequenceWriter writes, SequenceReader reads back —
// frame names, odometry and pixels — and bad folders get one clear line.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "divsnav/common/sequence_folder.h"
#include "scratch_dir.h"

namespace divsnav::common {
namespace {

namespace fs = std::filesystem;

class SequenceFolder : public testing::Test {
 protected:
  divsnav::test::ScratchDir scratch_{"divsnav-sequence"};
  fs::path dir_ = scratch_ / "sequence";  // not there until a test makes it
};

cv::Mat frameOf(int k) {
  cv::Mat frame(12, 20, CV_8UC1);
  for (int y = 0; y < frame.rows; ++y) {
    for (int x = 0; x < frame.cols; ++x) {
      frame.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(k * 31 + x * 7 + y);
    }
  }
  return frame;
}

TEST_F(SequenceFolder, WhatIsWrittenIsReadBackExactly) {
  // GIVEN a writer given frames as cv::Mat and as borrowed views, odometry with awkward numbers
  SequenceWriter writer;
  std::string error;
  ASSERT_TRUE(writer.open(dir_, &error)) << error;
  const double third = 1.0 / 3.0;
  for (int k = 0; k < 5; ++k) {
    const cv::Mat frame = frameOf(k);
    const OdometryRow row{"ignored",   0.1 * k, 0.015 * k + third * 1e-7,
                          -1e-300 * k, 1e6 + k, -third * k};
    if (k % 2 == 0) {
      ASSERT_TRUE(writer.write(frame, row, &error)) << error;
    } else {
      const core::ImageView view{frame.data, frame.cols, frame.rows,
                                 static_cast<std::ptrdiff_t>(frame.step)};
      ASSERT_TRUE(writer.write(view, row, &error)) << error;
    }
  }
  EXPECT_EQ(writer.frameCount(), 5U);
  // WHEN closed and read back
  ASSERT_TRUE(writer.close(&error)) << error;
  SequenceReader reader;
  ASSERT_TRUE(reader.open(dir_, &error)) << error;
  // THEN frames are named frame_000000.png … in order, with bit-exact odometry and pixels
  ASSERT_EQ(reader.size(), 5U);
  ASSERT_TRUE(reader.hasOdometry());
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(reader.frames()[k].filename(), SequenceWriter::frameName(k));
    const OdometryRow& row = reader.odometry()[k];
    const double kd = static_cast<double>(k);
    EXPECT_EQ(row.frame, SequenceWriter::frameName(k));
    EXPECT_EQ(row.time_s, 0.1 * kd);
    EXPECT_EQ(row.distance_m, 0.015 * kd + third * 1e-7);
    EXPECT_EQ(row.x_m, -1e-300 * kd);
    EXPECT_EQ(row.y_m, 1e6 + kd);
    EXPECT_EQ(row.theta_rad, -third * kd);
    const auto image = reader.readGray(k, &error);
    ASSERT_TRUE(image.has_value()) << error;
    EXPECT_EQ(cv::norm(*image, frameOf(static_cast<int>(k)), cv::NORM_INF), 0.0) << k;
  }
  EXPECT_EQ(SequenceWriter::frameName(12), "frame_000012.png");
  EXPECT_FALSE(reader.readGray(5, &error).has_value());
}

TEST_F(SequenceFolder, AnAbandonedWriterStillLeavesACompleteFolder) {
  // GIVEN a writer destroyed without close() (the simulator's early returns)
  std::string error;
  {
    SequenceWriter writer;
    ASSERT_TRUE(writer.open(dir_, &error)) << error;
    ASSERT_TRUE(writer.write(frameOf(0), {"", 0.0, 0.0, 0.0, 0.0, 0.0}, &error)) << error;
    ASSERT_TRUE(writer.write(frameOf(1), {"", 0.1, 0.02, 0.0, 0.0, 0.0}, &error)) << error;
  }
  // THEN the folder reads as a two-frame sequence with odometry, and no temporary file is left
  SequenceReader reader;
  ASSERT_TRUE(reader.open(dir_, &error)) << error;
  EXPECT_EQ(reader.size(), 2U);
  EXPECT_EQ(reader.odometry().size(), 2U);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 3);
}

TEST_F(SequenceFolder, ReopeningReplacesItsOwnSequenceButRefusesOtherFrames) {
  // GIVEN a folder holding a three-frame sequence this writer wrote
  std::string error;
  SequenceWriter writer;
  ASSERT_TRUE(writer.open(dir_, &error)) << error;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(writer.write(frameOf(k), {"", 0.1 * k, 0.1 * k, 0, 0, 0}, &error)) << error;
  }
  ASSERT_TRUE(writer.close(&error)) << error;
  // WHEN a one-frame sequence is written there again (divs-sim run into the same --out)
  ASSERT_TRUE(writer.open(dir_, &error)) << error;
  ASSERT_TRUE(writer.write(frameOf(7), {"", 0.0, 0.0, 0, 0, 0}, &error)) << error;
  ASSERT_TRUE(writer.close(&error)) << error;
  // THEN the folder holds only the new sequence
  SequenceReader reader;
  ASSERT_TRUE(reader.open(dir_, &error)) << error;
  EXPECT_EQ(reader.size(), 1U);
  // WHEN the folder also holds someone else's image, THEN opening it for writing is refused
  // and the image is kept
  ASSERT_TRUE(cv::imwrite((dir_ / "holiday.jpg").string(), frameOf(1)));
  EXPECT_FALSE(writer.open(dir_, &error));
  EXPECT_NE(error.find("holiday.jpg"), std::string::npos) << error;
  EXPECT_TRUE(fs::exists(dir_ / "holiday.jpg"));
  EXPECT_TRUE(fs::exists(dir_ / "frame_000000.png"));
}

TEST_F(SequenceFolder, FramesAreListedInNameOrderWithOrWithoutOdometry) {
  // GIVEN frames of every accepted kind, named out of order, and files that are not frames
  fs::create_directories(dir_);
  ASSERT_TRUE(cv::imwrite((dir_ / "b.PNG").string(), frameOf(1)));
  ASSERT_TRUE(cv::imwrite((dir_ / "a.pgm").string(), frameOf(0)));
  ASSERT_TRUE(cv::imwrite((dir_ / "c.jpg").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(9, 9, 9))));
  std::ofstream(dir_ / "notes.txt") << "not a frame";
  // WHEN the folder is opened
  SequenceReader reader;
  std::string error;
  ASSERT_TRUE(reader.open(dir_, &error)) << error;
  // THEN the frames come in name order, without odometry, and a colour frame reads as gray
  ASSERT_EQ(reader.size(), 3U);
  EXPECT_EQ(reader.frames()[0].filename(), "a.pgm");
  EXPECT_EQ(reader.frames()[2].filename(), "c.jpg");
  EXPECT_FALSE(reader.hasOdometry());
  const auto colour = reader.readGray(2, &error);
  ASSERT_TRUE(colour.has_value()) << error;
  EXPECT_EQ(colour->type(), CV_8UC1);
}

TEST_F(SequenceFolder, BadFoldersAreOneClearLine) {
  SequenceReader reader;
  std::string error;
  // GIVEN no folder, THEN it says so
  EXPECT_FALSE(reader.open(dir_, &error));
  EXPECT_NE(error.find("not a sequence folder"), std::string::npos) << error;
  // GIVEN an empty folder
  fs::create_directories(dir_);
  EXPECT_FALSE(reader.open(dir_, &error));
  EXPECT_NE(error.find("no frames"), std::string::npos) << error;
  // GIVEN an odometry.csv with a bad number on line 3, THEN the error names file and line
  ASSERT_TRUE(cv::imwrite((dir_ / "a.png").string(), frameOf(0)));
  ASSERT_TRUE(cv::imwrite((dir_ / "b.png").string(), frameOf(1)));
  std::ofstream(dir_ / "odometry.csv") << "frame,t,distance,x,y,theta\na.png,0,0,0,0,0\n"
                                       << "b.png,0.1,x,0,0,0\n";
  EXPECT_FALSE(reader.open(dir_, &error));
  EXPECT_NE(error.find("odometry.csv:3: distance 'x' is not a number"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
  EXPECT_EQ(reader.size(), 0U) << "a failed open leaves the reader empty";
  // GIVEN a row naming another frame
  std::ofstream(dir_ / "odometry.csv") << "frame,t,distance,x,y,theta\na.png,0,0,0,0,0\n"
                                       << "c.png,0.1,0.1,0,0,0\n";
  EXPECT_FALSE(reader.open(dir_, &error));
  EXPECT_NE(error.find("odometry.csv:3: frame 'c.png'"), std::string::npos) << error;
  // GIVEN rows by index instead of name, THEN it opens
  std::ofstream(dir_ / "odometry.csv") << "frame,t,distance,x,y,theta\n0,0,0,0,0,0\n"
                                       << "1,0.1,0.1,0,0,0\n";
  EXPECT_TRUE(reader.open(dir_, &error)) << error;
  // GIVEN a corrupt frame, THEN reading it names the file
  std::ofstream(dir_ / "b.png", std::ios::trunc) << "not a png";
  ASSERT_TRUE(reader.open(dir_, &error)) << error;
  EXPECT_FALSE(reader.readGray(1, &error).has_value());
  EXPECT_NE(error.find("b.png: unreadable image"), std::string::npos) << error;
}

TEST(OdometryCsv, ParsesAndRefusesWithLineNumbers) {
  std::vector<OdometryRow> rows;
  std::string error;
  // GIVEN CRLF line ends, blank lines and spaces, THEN it parses
  ASSERT_TRUE(parseOdometryCsv("frame,t,distance,x,y,theta\r\n a.png , 0 ,1e-3,2,3,4\r\n\r\n",
                               "o.csv", rows, &error))
      << error;
  ASSERT_EQ(rows.size(), 1U);
  EXPECT_EQ(rows[0].frame, "a.png");
  EXPECT_EQ(rows[0].distance_m, 1e-3);
  // GIVEN a wrong header, too few fields, a decreasing distance or time, a non-finite number
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {"frame,t,d,x,y,theta\n", "o.csv:1: header"},
           {"frame,t,distance,x,y,theta\na,0,0,0,0\n", "o.csv:2: expected 6 fields, found 5"},
           {"frame,t,distance,x,y,theta\na,0,1,0,0,0\nb,1,0.5,0,0,0\n", "o.csv:3: distance"},
           {"frame,t,distance,x,y,theta\na,1,0,0,0,0\n\nb,0,0,0,0,0\n", "o.csv:4: time"},
           {"frame,t,distance,x,y,theta\na,0,0,inf,0,0\n", "o.csv:2: x 'inf' is not a number"}}) {
    // THEN it refuses with the file and line
    EXPECT_FALSE(parseOdometryCsv(text, "o.csv", rows, &error)) << text;
    EXPECT_EQ(error.rfind(expected, 0), 0U) << error;
  }
  // AND what formatOdometryCsv writes, it parses back
  const std::vector<OdometryRow> written = {{"f0.png", 0.0, 0.0, 0.1, 0.2, -0.3},
                                            {"f1.png", 1.0 / 3.0, 2.0 / 3.0, 1e-9, 1e9, 3.0}};
  const std::string text = formatOdometryCsv(written);
  EXPECT_EQ(text.rfind("frame,t,distance,x,y,theta\nf0.png,0,0,0.1,0.2,-0.3\n", 0), 0U) << text;
  ASSERT_TRUE(parseOdometryCsv(text, "o.csv", rows, &error)) << error;
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[1].time_s, 1.0 / 3.0);
  EXPECT_EQ(rows[1].y_m, 1e9);
}

}  // namespace
}  // namespace divsnav::common
