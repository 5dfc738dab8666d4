// divs-report on a synthetic divsd flight log of an hour-long replay's shape, shortened (a
// 60 s teach, a 240 s replay of its route; tools/divs-bench/synthetic_flight_log.h, the log
// divs-report-bench times at full length): the summary's message counts, distances, route and
// pairing equal what the generator wrote, the strip holds 8 pairings of frames and change
// images, and the report stays small. Not timed (divs-report-bench is the timing).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "scratch_dir.h"
#include "synthetic_flight_log.h"

namespace fs = std::filesystem;

namespace {

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> valuesAfter(const std::string& text, const std::string& prefix) {
  std::vector<std::string> out;
  for (std::size_t at = text.find(prefix); at != std::string::npos;
       at = text.find(prefix, at + 1)) {
    const std::size_t begin = at + prefix.size();
    out.push_back(text.substr(begin, text.find_first_of("\"<", begin) - begin));
  }
  return out;
}

/// The summary's cell for row \a key ("<th>KEY</th><td>VALUE</td>").
std::string cell(const std::string& html, const std::string& key) {
  std::string row = "<th>";
  row.append(key).append("</th><td>");
  const std::vector<std::string> v = valuesAfter(html, row);
  if (v.size() == 1) {
    return v[0];
  }
  std::string count = std::to_string(v.size());  // appended: GCC 12 warns falsely on a + chain
  return count.append(" rows");
}

TEST(SyntheticReport, CountsDistancesRouteAndStripMatchWhatWasWritten) {
  const divsnav::test::ScratchDir scratch("divs-report-synthetic");
  const fs::path& dir = scratch.path();
  const fs::path log = dir / "log.mcap";
  divsnav::bench::SyntheticFlightLog written;
  ASSERT_FALSE(divsnav::bench::writeSyntheticFlightLog(log, 60.0, 240.0, written));
  ASSERT_GT(written.messages, 100000U);

  const std::string command = std::string(DIVS_REPORT) + " " + log.string() + " --out " +
                              (dir / "report").string() + " > " + (dir / "out.txt").string() +
                              " 2> " + (dir / "err.txt").string();
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << readFile(dir / "err.txt");
  const std::string html = readFile(dir / "report" / "index.html");
  ASSERT_FALSE(html.empty());

  EXPECT_EQ(cell(html, "messages"), std::to_string(written.messages));
  EXPECT_EQ(cell(html, "/can/frames"), std::to_string(written.can_frames));
  EXPECT_EQ(cell(html, "/divs/drift_estimate"), std::to_string(written.replay_frames));
  EXPECT_EQ(cell(html, "/divs/change_image"),
            std::to_string(written.replay_change_images + written.teach_change_images));
  EXPECT_EQ(cell(html, "replay 1: estimates"), std::to_string(written.replay_estimates));
  EXPECT_EQ(valuesAfter(html, "id=\"replay-1-route\">"), std::vector<std::string>{"corridor"});
  EXPECT_EQ(valuesAfter(html, "id=\"teach-1-route\">"), std::vector<std::string>{"corridor"});
  EXPECT_EQ(valuesAfter(html, "id=\"replay-1-teach\">"), std::vector<std::string>{"teach 1"});
  const std::vector<std::string> distance =
      valuesAfter(html, "id=\"replay-1-distance-m\" data-value=\"");
  ASSERT_EQ(distance.size(), 1U);
  EXPECT_NEAR(std::stod(distance[0]), written.replay_distance_m, 0.01);
  const std::vector<std::string> duration =
      valuesAfter(html, "id=\"replay-1-duration-s\" data-value=\"");
  ASSERT_EQ(duration.size(), 1U);
  EXPECT_NEAR(std::stod(duration[0]), 240.0, 0.05);
  // Loop timing percentiles from the generator's 9 ± 2 ms capture-to-command.
  const std::string p50 = cell(html, "capture → command p50");
  ASSERT_NE(p50.find(" µs"), std::string::npos) << p50;
  EXPECT_NEAR(std::stod(p50), 9000.0, 500.0);

  // The strip: 8 pairings, each with its replay and teach frame and change image (JPEG).
  const std::size_t strip = html.find("id=\"fig-thumbnails-1\"");
  ASSERT_NE(strip, std::string::npos);
  const std::string table = html.substr(strip, html.find("</table>", strip) - strip);
  EXPECT_EQ(valuesAfter(table, "data-replay-distance-m=\"").size(), 8U);
  EXPECT_EQ(valuesAfter(table, "src=\"data:image/jpeg;base64,/9j/").size(), 32U);
  EXPECT_EQ(table.find("class=\"missing\""), std::string::npos);
  for (const char* id : {"fig-paths-odometry", "fig-shift-1-columns", "fig-likelihood-1",
                         "fig-commands-1-angular", "fig-timeline-svg"}) {
    std::string attribute = "id=\"";  // appended: GCC 12 warns falsely on a + chain
    attribute.append(id).append("\"");
    EXPECT_NE(html.find(attribute), std::string::npos) << id;
  }
  EXPECT_LT(html.size(), 4U << 20) << "decimated figures: a few MB at most";
}

}  // namespace
