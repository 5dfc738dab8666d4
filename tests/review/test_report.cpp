// divs-report end to end: divs-sim runs a scenario with an initial offset into a temporary
// folder, divs-report reads that folder's log.mcap, and the page is checked: every figure by
// id with plotted elements, thumbnails that decode as JPEG, no network reference, and the
// summary's final lateral error equal to the one divs-sim computes from its own results
// (metrics.json). Then bad input: exit status 2, one line on stderr, no index.html.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <turbojpeg.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "divsnav/log/base64.h"
#include "divsnav/log/mcap_writer.h"
#include "divsnav/review/flight_log_data.h"
#include "scratch_dir.h"

namespace fs = std::filesystem;

namespace {

// Every quoted value that follows \a prefix in \a text (up to the next double quote), in order.
// (A scanner, not std::regex: GCC 12's <regex> warns falsely under -fsanitize=address.)
std::vector<std::string> valuesAfter(const std::string& text, const std::string& prefix) {
  std::vector<std::string> out;
  for (std::size_t at = text.find(prefix); at != std::string::npos;
       at = text.find(prefix, at + 1)) {
    const std::size_t begin = at + prefix.size();
    const std::size_t end = text.find('"', begin);
    if (end == std::string::npos) {
      break;
    }
    out.push_back(text.substr(begin, end - begin));
  }
  return out;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs \a command with stdout and stderr to files; the exit status.
int run(const std::string& command, const fs::path& err_file) {
  const std::string full =
      command + " > " + (err_file.string() + ".out") + " 2> " + err_file.string();
  const int status = std::system(full.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The element with id="\a id" through its closing tag \a tag.
std::string element(const std::string& html, const std::string& tag, const std::string& id) {
  const std::size_t at = html.find("id=\"" + id + "\"");
  if (at == std::string::npos) {
    return "";
  }
  const std::size_t open = html.rfind("<" + tag, at);
  const std::size_t close = html.find("</" + tag + ">", at);
  if (open == std::string::npos || close == std::string::npos) {
    return "";
  }
  return html.substr(open, close - open);
}

class ReportTest : public ::testing::Test {
 protected:
  /// Runs divs-report with \a args; expects status 2, one stderr line, no index.html in \a out.
  void expectBadInput(const std::string& args, const fs::path& out) {
    const fs::path err = dir_ / "err.txt";
    EXPECT_EQ(run(std::string(DIVS_REPORT) + " " + args, err), 2) << args;
    const std::string text = readFile(err);
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << args << ": " << text;
    EXPECT_EQ(text.find('\r'), std::string::npos) << args << ": " << text;
    EXPECT_EQ(text.rfind("divs-report: ", 0), 0U) << text;
    EXPECT_FALSE(fs::exists(out / "index.html")) << args;
    if (fs::is_directory(out)) {
      for (const auto& entry : fs::directory_iterator(out)) {
        ADD_FAILURE() << "left behind: " << entry.path();
      }
    }
  }

  const divsnav::test::ScratchDir dir_{"divs-report-test"};  // kept when the test failed
};

TEST_F(ReportTest, OffsetScenarioReportHasEveryFigureAndTheSimulatorsFinalError) {
  const fs::path sim = dir_ / "sim";
  const fs::path out = dir_ / "report";
  ASSERT_EQ(
      run(std::string(DIVS_SIM) + " run " + SCENARIO + " --out " + sim.string(), dir_ / "sim.err"),
      0)
      << readFile(dir_ / "sim.err");
  ASSERT_EQ(run(std::string(DIVS_REPORT) + " " + sim.string() + " --out " + out.string(),
                dir_ / "report.err"),
            0)
      << readFile(dir_ / "report.err");
  // Not a terminal, a short log: quiet (no bar's carriage returns in a CI log).
  EXPECT_EQ(readFile(dir_ / "report.err"), "");
  // Progress as lines, one per quarter of the messages read, the last at 100%.
  ASSERT_EQ(run(std::string(DIVS_REPORT) + " " + sim.string() + " --progress lines --out " +
                    (dir_ / "report-lines").string(),
                dir_ / "lines.err"),
            0);
  const std::string lines = readFile(dir_ / "lines.err");
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 4) << lines;
  EXPECT_NE(lines.find("divs-report: read 100% ("), std::string::npos) << lines;
  EXPECT_EQ(lines.find('\r'), std::string::npos) << lines;
  // As a bar (a terminal's): redrawn in place, ending on its full count and a newline.
  ASSERT_EQ(run(std::string(DIVS_REPORT) + " " + sim.string() + " --progress bar --out " +
                    (dir_ / "report-bar").string(),
                dir_ / "bar.err"),
            0);
  const std::string bar = readFile(dir_ / "bar.err");
  EXPECT_NE(bar.find("\rreading [##############################] "), std::string::npos) << bar;
  ASSERT_FALSE(bar.empty());
  EXPECT_EQ(bar.back(), '\n');

  const std::string html = readFile(out / "index.html");
  ASSERT_FALSE(html.empty());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0U);
  EXPECT_NE(html.find("</html>"), std::string::npos);

  // Every figure, with plotted elements.
  struct Figure {
    std::string id;
    std::string plotted;
  };
  for (const Figure& f : std::vector<Figure>{{"fig-paths-odometry", "<polyline"},
                                             {"fig-paths-truth", "<polyline"},
                                             {"fig-shift-1-columns", "<circle"},
                                             {"fig-shift-1-confidence", "<polyline"},
                                             {"fig-likelihood-1", "data:image/png;base64,"},
                                             {"fig-likelihood-1", "<circle"},
                                             {"fig-commands-1-angular", "<polyline"},
                                             {"fig-commands-1-delta-theta", "<polyline"},
                                             {"fig-commands-1-delta-y", "<polyline"},
                                             {"fig-timeline-svg", "<title>replaying"}}) {
    const std::string svg = element(html, "svg", f.id);
    ASSERT_FALSE(svg.empty()) << f.id;
    EXPECT_NE(svg.find(f.plotted), std::string::npos) << f.id;
  }
  for (const std::string section : {"fig-paths", "fig-shift", "fig-likelihood", "fig-thumbnails",
                                    "fig-commands", "fig-timeline"}) {
    const std::string s = element(html, "section", section);
    ASSERT_FALSE(s.empty()) << section;
    EXPECT_EQ(s.find("class=\"empty\""), std::string::npos) << section << " is empty";
  }
  // Both paths of the truth figure: teach and replay.
  const std::string truth = element(html, "svg", "fig-paths-truth");
  EXPECT_NE(truth.find("true teach 1"), std::string::npos);
  EXPECT_NE(truth.find("true replay 1"), std::string::npos);
  // Thumbnails: replay and teach rows, ~8 columns, each a JPEG.
  const std::string thumbs = element(html, "table", "fig-thumbnails-1");
  int images = 0;
  tjhandle tj = tjInitDecompress();
  ASSERT_NE(tj, nullptr);
  for (const std::string& b64 : valuesAfter(thumbs, "src=\"data:image/jpeg;base64,")) {
    EXPECT_EQ(b64.rfind("/9j/", 0), 0U);
    std::vector<std::uint8_t> jpeg =
        divsnav::log::decodeBase64(b64).value_or(std::vector<std::uint8_t>{});
    int width = 0, height = 0, subsampling = 0, colorspace = 0;
    EXPECT_EQ(tjDecompressHeader3(tj, jpeg.data(), static_cast<unsigned long>(jpeg.size()), &width,
                                  &height, &subsampling, &colorspace),
              0);
    EXPECT_GT(width, 0);
    EXPECT_GT(height, 0);
    ++images;
  }
  tjDestroy(tj);
  EXPECT_EQ(images, 32) << "8 replay frames, their 8 teach frames, and the change images of both";
  EXPECT_EQ(thumbs.find("class=\"missing\""), std::string::npos);
  // Each teach frame was taken where its replay frame was (the robot follows the route): the
  // pairing by teach_index is right, not off by the frames selected before the first vector.
  const std::vector<std::string> replay_at = valuesAfter(thumbs, "data-replay-distance-m=\"");
  const std::vector<std::string> teach_at = valuesAfter(thumbs, "data-teach-distance-m=\"");
  ASSERT_EQ(replay_at.size(), teach_at.size());
  for (std::size_t i = 0; i < replay_at.size(); ++i) {
    EXPECT_NEAR(std::stod(replay_at[i]), std::stod(teach_at[i]), 0.05);
  }
  EXPECT_EQ(replay_at.size(), 8U);

  // Self-contained: no network reference but the SVG namespace.
  std::string stripped = html;
  const std::string ns = "xmlns=\"http://www.w3.org/2000/svg\"";
  for (std::size_t at = stripped.find(ns); at != std::string::npos; at = stripped.find(ns)) {
    stripped.erase(at, ns.size());
  }
  EXPECT_EQ(stripped.find("http://"), std::string::npos);
  EXPECT_EQ(stripped.find("https://"), std::string::npos);
  EXPECT_EQ(stripped.find("<script"), std::string::npos);
  EXPECT_EQ(stripped.find("<link"), std::string::npos);

  // The summary's final lateral error, from the log, against divs-sim's own metrics.
  const nlohmann::json metrics = nlohmann::json::parse(readFile(sim / "metrics.json"));
  const std::vector<std::string> final_lateral =
      valuesAfter(html, "id=\"replay-1-final-lateral-error-m\" data-value=\"");
  ASSERT_EQ(final_lateral.size(), 1U);
  const double from_log = std::stod(final_lateral[0]);
  const double from_sim = metrics.at("final_lateral_error_m").get<double>();
  EXPECT_NEAR(from_log, from_sim, 1e-3);
  const std::vector<std::string> max_lateral =
      valuesAfter(html, "id=\"replay-1-max-lateral-error-m\" data-value=\"");
  ASSERT_EQ(max_lateral.size(), 1U);
  EXPECT_NEAR(std::stod(max_lateral[0]), metrics.at("max_lateral_error_m").get<double>(), 1e-3);
  EXPECT_GT(std::stod(max_lateral[0]), 0.005) << "the offset scenario's error is not all zero";
  EXPECT_NE(html.find(">divs-sim</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>/odometry</th>"), std::string::npos);
  // The scenario's parameters, from the log's metadata (corridor_demo's [replay] offset).
  const std::string parameters = element(html, "table", "parameters-scenario");
  EXPECT_NE(parameters.find("<th>replay.initial_heading_offset_deg</th><td>5.0</td>"),
            std::string::npos)
      << parameters;
  EXPECT_NE(parameters.find("<th>world.texture_dir</th><td>&quot;&quot;</td>"), std::string::npos)
      << "the comment after the value is dropped";

  // The log file itself, not its folder, gives the same page.
  const fs::path out2 = dir_ / "report2";
  ASSERT_EQ(
      run(std::string(DIVS_REPORT) + " " + (sim / "log.mcap").string() + " --out " + out2.string(),
          dir_ / "report2.err"),
      0);
  EXPECT_EQ(readFile(out2 / "index.html"), html);
  for (const auto& entry : fs::directory_iterator(out2)) {
    EXPECT_EQ(entry.path().filename(), "index.html") << "no temporary file left";
  }
}

TEST_F(ReportTest, BadInputExitsTwoWithOneLineAndNoIndex) {
  const fs::path out = dir_ / "out";
  expectBadInput((dir_ / "missing.mcap").string() + " --out " + out.string(), out);
  // A folder without log.mcap.
  fs::create_directories(dir_ / "empty-run");
  expectBadInput((dir_ / "empty-run").string() + " --out " + out.string(), out);
  // Not an MCAP file.
  std::ofstream(dir_ / "text.mcap") << "this is not an MCAP file\n";
  expectBadInput((dir_ / "text.mcap").string() + " --out " + out.string(), out);
  // An MCAP file without flight-log channels.
  {
    divsnav::log::McapWriter writer;
    ASSERT_FALSE(writer.open(dir_ / "other.mcap"));
    const auto channel = writer.addChannel(0, "/something/else", "json");
    ASSERT_TRUE(channel);
    const std::string msg = "{\"a\":1}";
    ASSERT_FALSE(writer.write(*channel, 1, 1, msg.data(), msg.size()));
    ASSERT_FALSE(writer.close());
  }
  expectBadInput((dir_ / "other.mcap").string() + " --out " + out.string(), out);
  // A flight log cut short (a copy that stopped mid-way: no footer, no summary).
  {
    divsnav::log::McapWriter writer;
    ASSERT_FALSE(writer.open(dir_ / "whole.mcap"));
    const auto channel = writer.addChannel(0, "/odometry", "json");
    ASSERT_TRUE(channel);
    for (int i = 0; i < 2000; ++i) {
      const std::string msg = "{\"timestamp_ns\":" + std::to_string(i) +
                              ",\"distance_m\":" + std::to_string(0.01 * i) + "}";
      ASSERT_FALSE(writer.write(*channel, static_cast<std::uint64_t>(i),
                                static_cast<std::uint64_t>(i), msg.data(), msg.size()));
    }
    ASSERT_FALSE(writer.close());
  }
  {
    const std::string whole = readFile(dir_ / "whole.mcap");
    std::ofstream(dir_ / "truncated.mcap", std::ios::binary)
        .write(whole.data(), static_cast<std::streamsize>(whole.size() / 2));
  }
  expectBadInput((dir_ / "truncated.mcap").string() + " --out " + out.string(), out);
  // An empty file.
  std::ofstream(dir_ / "empty.mcap").close();
  expectBadInput((dir_ / "empty.mcap").string() + " --out " + out.string(), out);
  // Missing --out.
  expectBadInput((dir_ / "other.mcap").string(), out);
  // An --out that cannot be a folder (under a regular file: fails even as root).
  const fs::path log = dir_ / "run" / "log.mcap";
  fs::create_directories(log.parent_path());
  fs::copy_file(dir_ / "other.mcap", log);
  std::ofstream(dir_ / "file") << "x";
  expectBadInput((dir_ / "text.mcap").string() + " --out " + (dir_ / "file" / "sub").string(),
                 dir_ / "file" / "sub");
}

TEST(Percentile, NearestRank) {
  using divsnav::review::percentile;
  std::vector<float> v;
  for (int i = 100; i >= 1; --i) {
    v.push_back(static_cast<float>(i));
  }
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 50.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.99), 99.0);
  EXPECT_DOUBLE_EQ(percentile(v, 1.0), 100.0);
  EXPECT_DOUBLE_EQ(percentile({}, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(percentile({7.0F}, 0.01), 7.0);
}

}  // namespace
