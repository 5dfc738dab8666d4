// divs-eval end to end: the tool is run as a user would, on sequence folders written to a
// temporary directory, and its CSV output and exit status are checked.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "divsnav/common/sequence_folder.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;

struct Run {
  int status;
  std::string out;
  std::string err;
};

Run run(const std::string& args) {
  const divsnav::test::ScratchDir scratch("divs-eval-run");
  const fs::path out = scratch / "out.txt";
  const fs::path err = scratch / "err.txt";
  const std::string command =
      std::string(DIVS_EVAL) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int raw = std::system(command.c_str());
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  return Run{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
}

std::vector<std::vector<std::string>> readCsv(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream s(line);
    std::string f;
    while (std::getline(s, f, ',')) {
      fields.push_back(f);
    }
    rows.push_back(fields);
  }
  return rows;
}

int lineCount(const std::string& text) {
  int n = 0;
  for (const char c : text) {
    n += c == '\n' ? 1 : 0;
  }
  return n;
}

/// The temporary files (".NAME.tmp.PID.N") an atomic write left under \a dir.
std::vector<std::string> leftoverTemporaries(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().filename().string().find(".tmp.") != std::string::npos) {
      found.push_back(entry.path().string());
    }
  }
  return found;
}

class DivsEval : public testing::Test {
 protected:
  // (A parameterised test's name holds a '/': a directory named after it directly would be
  // a folder inside a folder, and only the inner one removed.)
  const divsnav::test::ScratchDir dir_{"divs_eval_test"};
};

TEST_F(DivsEval, ShiftOfASyntheticPairIsTheGeneratedShift) {
  // GIVEN a teach/replay pair whose replay view is moved 4 columns right, gain ×1.5
  const auto synth = run("synth " + (dir_ / "seq").string() +
                         " --shift-columns 4 --frames 40 --width 600 --height 200 --gain 1.5");
  ASSERT_EQ(synth.status, 0) << synth.err;
  // WHEN divs-eval shift runs on them
  const fs::path csv = dir_ / "shift.csv";
  const auto r = run("shift " + (dir_ / "seq/teach").string() + " " +
                     (dir_ / "seq/replay").string() + " --csv " + csv.string());
  ASSERT_EQ(r.status, 0) << r.err;
  // THEN each row has the DESIGN.md columns and estimates +4 with the law's Δθ = 4°, Δy = 4 cm
  const auto rows = readCsv(csv);
  ASSERT_GE(rows.size(), 2U);
  ASSERT_EQ(rows[0].size(), 6U + 99U);
  EXPECT_EQ(rows[0][0], "frame");
  EXPECT_EQ(rows[0][1], "teach_frame");
  EXPECT_EQ(rows[0][2], "shift");
  EXPECT_EQ(rows[0][5], "delta_y_m");
  EXPECT_EQ(rows[0][6], "S-49");
  EXPECT_EQ(rows[0][55], "S0");
  EXPECT_EQ(rows[0][104], "S49");
  // 40 frames, w = 25: the replay has change vectors from its 26th frame on
  EXPECT_EQ(rows.size(), 1U + 15U);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][0], rows[i][1]) << "same distance → same frame";
    EXPECT_EQ(rows[i][2], "4");
    EXPECT_DOUBLE_EQ(std::stod(rows[i][4]), 4.0);
    EXPECT_DOUBLE_EQ(std::stod(rows[i][5]), 0.04);
  }
  EXPECT_NE(r.out.find("median shift +4 columns"), std::string::npos) << r.out;
}

TEST_F(DivsEval, AFrozenOrBlankReplayHasRowsWithoutAnEstimate) {
  // GIVEN a synthetic teach and replays made of its frames, the camera freezing after frame 30
  // (the same frame again and again) or going blank (a lens cap), odometry still advancing
  ASSERT_EQ(run("synth " + (dir_ / "seq").string() +
                " --shift-columns 0 --frames 60 --width 400 --height 120")
                .status,
            0);
  for (const std::string fault : {"frozen", "blank"}) {
    const fs::path replay = dir_ / fault;
    divsnav::common::SequenceWriter writer;
    std::string error;
    ASSERT_TRUE(writer.open(replay, &error)) << error;
    cv::Mat last;
    for (int k = 0; k < 60; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06d.png", k);
      cv::Mat frame = cv::imread((dir_ / "seq/replay" / name).string(), cv::IMREAD_GRAYSCALE);
      ASSERT_FALSE(frame.empty()) << name;
      if (k >= 30) {
        frame = fault == "frozen" ? last : cv::Mat(frame.size(), CV_8UC1, cv::Scalar(0));
      }
      last = frame;
      ASSERT_TRUE(writer.write(frame, {"", 0.05 * k, 0.016 * k, 0.016 * k, 0, 0}, &error)) << error;
    }
    ASSERT_TRUE(writer.close(&error)) << error;
    // WHEN divs-eval shift compares it with the teach
    const fs::path csv = dir_ / (fault + ".csv");
    const auto r = run("shift " + (dir_ / "seq/teach").string() + " " + replay.string() +
                       " --csv " + csv.string());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto rows = readCsv(csv);
    // THEN frames 25–30 are estimates (0 columns), and from frame 31 on (frame 30 still differs
    // from 29 when the view goes blank) every row has no estimate: empty shift, confidence,
    // delta_theta_deg and delta_y_m — never the full-scale s = −49 of an all-zero S
    ASSERT_EQ(rows.size(), 1U + 35U) << fault;
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const int frame = 24 + static_cast<int>(i);
      ASSERT_EQ(rows[i].size(), 6U + 99U) << fault << " row " << i;
      if (frame <= 29 || (fault == "blank" && frame == 30)) {
        EXPECT_EQ(rows[i][2], "0") << fault << " frame " << frame;
      } else {
        for (std::size_t f = 2; f <= 5; ++f) {
          EXPECT_EQ(rows[i][f], "") << fault << " frame " << frame << " field " << f;
        }
      }
    }
  }
}

TEST_F(DivsEval, VectorsWritesOneRowPerSelectedFrameWithDValues) {
  ASSERT_EQ(
      run("synth " + (dir_ / "seq").string() + " --frames 30 --width 320 --height 120").status, 0);
  const fs::path csv = dir_ / "v.csv";
  const auto r = run("vectors " + (dir_ / "seq/teach").string() + " --csv " + csv.string() +
                     " --w 10 --d 20 --e 4");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = readCsv(csv);
  // 30 frames, w = 10 → vectors from the 11th frame: 20 rows of frame + 20 values
  ASSERT_EQ(rows.size(), 21U);
  EXPECT_EQ(rows[0].size(), 21U);
  EXPECT_EQ(rows[0][20], "v19");
  EXPECT_EQ(rows[1][0], "frame_000010.png");
  double sum = 0;
  for (std::size_t j = 1; j < rows[1].size(); ++j) {
    sum += std::stod(rows[1][j]);
  }
  EXPECT_GT(sum, 0.0) << "a textured corridor walked forward changes";
}

TEST_F(DivsEval, FrameSelectionFollowsOdometryDistance) {
  // GIVEN frames every 1.1 cm with q = 2 cm → every other frame selected
  const fs::path seq = dir_ / "seq";
  divsnav::common::SequenceWriter writer;
  std::string error;
  ASSERT_TRUE(writer.open(seq, &error)) << error;
  for (int k = 0; k < 30; ++k) {
    cv::Mat frame(40, 80, CV_8UC1);
    cv::randu(frame, 0, 256);
    ASSERT_TRUE(writer.write(frame, {"", 0.1 * k, 0.011 * k, 0, 0, 0}, &error)) << error;
  }
  ASSERT_TRUE(writer.close(&error)) << error;
  const fs::path csv = dir_ / "v.csv";
  const auto r =
      run("vectors " + seq.string() + " --csv " + csv.string() + " --q 0.02 --w 3 --d 8 --e 2");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = readCsv(csv);
  // selected: frames 0, 2, 4, … 28 (every 2.2 cm): 15; w = 3 → vectors from the 4th on
  ASSERT_EQ(rows.size(), 1U + 12U);
  EXPECT_EQ(rows[1][0], "frame_000006.png");
  EXPECT_EQ(rows[2][0], "frame_000008.png");
}

struct BadInput {
  const char* name;
  const char* args;  // {d} is the test directory
  const char* mentions;
};

class DivsEvalBadInput : public DivsEval, public testing::WithParamInterface<BadInput> {};

TEST_P(DivsEvalBadInput, OneClearLineAndExit2) {
  // GIVEN a good sequence, a corrupt one, a mismatched one and an empty folder
  ASSERT_EQ(
      run("synth " + (dir_ / "good").string() + " --frames 30 --width 200 --height 60").status, 0);
  fs::create_directories(dir_ / "empty");
  fs::create_directories(dir_ / "corrupt");
  fs::copy(dir_ / "good/teach/frame_000000.png", dir_ / "corrupt/a.png");
  std::ofstream(dir_ / "corrupt/b.png") << "not a png";
  fs::create_directories(dir_ / "mixed");
  fs::copy(dir_ / "good/teach/frame_000000.png", dir_ / "mixed/a.png");
  cv::imwrite((dir_ / "mixed/b.png").string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(3)));
  fs::create_directories(dir_ / "badodo");
  fs::copy(dir_ / "good/teach/frame_000000.png", dir_ / "badodo/a.png");
  std::ofstream(dir_ / "badodo/odometry.csv") << "frame,t,distance,x,y,theta\na.png,0,zero,0,0,0\n";
  fs::create_directories(dir_ / "noodo");
  fs::copy(dir_ / "good/teach/frame_000000.png", dir_ / "noodo/a.png");
  fs::copy(dir_ / "good/teach/frame_000001.png", dir_ / "noodo/b.png");
  const fs::path keep = dir_ / "existing.csv";
  std::ofstream(keep) << "precious\n";

  std::string args = GetParam().args;
  for (std::size_t at; (at = args.find("{d}")) != std::string::npos;) {
    args.replace(at, 3, dir_.string());
  }
  // WHEN divs-eval runs on bad input
  const auto r = run(args);
  // THEN exit 2, exactly one line on stderr naming the problem, and no output clobbered
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(GetParam().mentions), std::string::npos) << r.err;
  std::ifstream in(keep);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "precious");
  EXPECT_EQ(leftoverTemporaries(dir_), std::vector<std::string>{});
}

TEST_F(DivsEval, AnUnwritableOutputIsOneLineWithPathAndReasonAndNoTemporaryFileIsLeft) {
  // GIVEN a good sequence, a regular file and a directory (as root, permissions would not stop
  // the write: a path through a regular file and a directory as target do)
  ASSERT_EQ(
      run("synth " + (dir_ / "good").string() + " --frames 30 --width 200 --height 60").status, 0);
  std::ofstream(dir_ / "file") << "precious\n";
  fs::create_directories(dir_ / "taken");
  struct Case {
    std::string command;
    fs::path csv;
    std::string reason;
  };
  for (const Case& c : {
           // fails creating the temporary file, before any frame is read
           Case{"vectors", dir_ / "file/out.csv", "Not a directory"},
           // fails at the rename, after the whole CSV went to the temporary file
           Case{"vectors", dir_ / "taken", "Is a directory"},
           Case{"shift " + (dir_ / "good/teach").string(), dir_ / "taken", "Is a directory"},
       }) {
    // WHEN divs-eval is asked to write its CSV there
    const auto r =
        run(c.command + " " + (dir_ / "good/teach").string() + " --csv " + c.csv.string());
    // THEN exit 2, one line naming the path and the system's reason, nothing else changed
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.csv.string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.reason), std::string::npos) << r.err;
    EXPECT_EQ(leftoverTemporaries(dir_), std::vector<std::string>{}) << c.csv;
    EXPECT_TRUE(fs::is_directory(dir_ / "taken"));
    EXPECT_TRUE(fs::is_empty(dir_ / "taken"));
    std::ifstream in(dir_ / "file");
    std::string content;
    std::getline(in, content);
    EXPECT_EQ(content, "precious");
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, DivsEvalBadInput,
    testing::Values(
        BadInput{"MissingFolder", "vectors {d}/nope --csv {d}/existing.csv", "no such directory"},
        BadInput{"EmptyFolder", "vectors {d}/empty --csv {d}/existing.csv", "no frames"},
        BadInput{"CorruptImage", "vectors {d}/corrupt --csv {d}/existing.csv --w 1 --e 2",
                 "unreadable image"},
        BadInput{"MismatchedSizes", "vectors {d}/mixed --csv {d}/existing.csv", "differs"},
        BadInput{"BadOdometry", "vectors {d}/badodo --csv {d}/existing.csv", "odometry.csv:2"},
        BadInput{"DistanceNeedsOdometry", "shift {d}/noodo {d}/noodo --csv {d}/existing.csv",
                 "no odometry.csv"},
        BadInput{"TeachReplaySizes",
                 "shift {d}/good/teach {d}/mixed --csv {d}/existing.csv --correspondence index",
                 "differs"},
        BadInput{"EAboveD", "vectors {d}/good/teach --csv {d}/existing.csv --d 5 --e 5", "divs.e"},
        BadInput{"WZero", "vectors {d}/good/teach --csv {d}/existing.csv --w 0", "divs.w"},
        BadInput{"BadRegion", "vectors {d}/good/teach --csv {d}/existing.csv --otsu-region mid",
                 "--otsu-region"},
        BadInput{"UnknownOption", "vectors {d}/good/teach --csv {d}/existing.csv --bogus 1",
                 "bogus"},
        BadInput{"NoSubcommand", "", "subcommand"},
        BadInput{"TooWideBins", "vectors {d}/good/teach --csv {d}/existing.csv --d 300 --e 5",
                 "fewer than divs.d"}),
    [](const testing::TestParamInfo<BadInput>& param_info) {
      return std::string(param_info.param.name);
    });

}  // namespace
