// The review report's SVG plot writer: nice ticks and ranges, data → pixel mapping (checked
// against coordinates computed by hand), the rendered polyline, legend and heat-map PNG.

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "divsnav/log/base64.h"
#include "divsnav/review/figures.h"
#include "divsnav/review/svg_plot.h"

namespace divsnav::review {
namespace {

// A 400 × 300 figure, margins left 60, right 20, top 30, bottom 50: the plot area is x 60..380
// (320 px) and y 30..250 (220 px).
PlotFrame knownFrame() {
  return PlotFrame{400, 300, 60, 20, 30, 50, "known", "x (m)", "y (m)"};
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

TEST(NiceTicks, StepsOfOneTwoFiveInsideTheRange) {
  EXPECT_EQ(niceTicks({0.3, 9.7}, 5), (std::vector<double>{2, 4, 6, 8}));
  EXPECT_EQ(niceTicks({0.0, 1.0}, 5),
            (std::vector<double>{0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0}));
  const std::vector<double> t = niceTicks({-37.0, 112.0}, 6);
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t, (std::vector<double>{0.0, 50.0, 100.0}));  // 149 / 6 ≈ 24.8 → step 50
  EXPECT_FALSE(std::signbit(t.front())) << "a tick at zero is +0, never printed -0";
}

TEST(NiceRange, WidensToTickMultiplesAndNeverDegenerates) {
  const AxisRange r = niceRange({0.3, 9.7}, 5);
  EXPECT_DOUBLE_EQ(r.min, 0.0);
  EXPECT_DOUBLE_EQ(r.max, 10.0);
  const AxisRange n = niceRange({-1.2, 3.7}, 5);  // 4.9 / 5 → step 1
  EXPECT_DOUBLE_EQ(n.min, -2.0);
  EXPECT_DOUBLE_EQ(n.max, 4.0);
  const AxisRange flat = niceRange({3.0, 3.0}, 5);
  EXPECT_LT(flat.min, 3.0);
  EXPECT_GT(flat.max, 3.0);
  const double inf = std::numeric_limits<double>::infinity();
  const AxisRange none = niceRange({inf, -inf}, 5);
  EXPECT_DOUBLE_EQ(none.min, 0.0);
  EXPECT_DOUBLE_EQ(none.max, 1.0);
}

TEST(SvgPlot, KnownPolylineMapsToHandComputedPixels) {
  SvgPlot plot(knownFrame());
  plot.setXRange({0.0, 10.0});
  plot.setYRange({0.0, 5.0});
  plot.addLine("path", {0.0, 2.0, 5.0, 10.0}, {0.0, 1.0, 2.5, 5.0}, "#123456");
  // x: 60 + x/10·320; y: 30 + (5 − y)/5·220.
  EXPECT_DOUBLE_EQ(plot.pixelX(2.0), 124.0);
  EXPECT_DOUBLE_EQ(plot.pixelY(1.0), 206.0);
  const std::string svg = plot.render("fig-known");
  EXPECT_NE(svg.find("points=\"60.00,250.00 124.00,206.00 220.00,140.00 380.00,30.00\""),
            std::string::npos)
      << svg;
  EXPECT_NE(svg.find("id=\"fig-known\""), std::string::npos);
  EXPECT_NE(svg.find(">path</text>"), std::string::npos);  // the legend
  EXPECT_NE(svg.find(">x (m)</text>"), std::string::npos);
  EXPECT_NE(svg.find(">y (m)</text>"), std::string::npos);
  // Ticks of a 0..10 axis: 0, 2, …, 10 under the plot area (y = 250 + 14).
  EXPECT_NE(svg.find("<text x=\"380.00\" y=\"264.00\" text-anchor=\"middle\">10</text>"),
            std::string::npos);
  EXPECT_NE(svg.find("<text x=\"55.00\" y=\"34.00\" text-anchor=\"end\">5</text>"),
            std::string::npos);
}

TEST(SvgPlot, AutomaticRangesAreTheDataWidenedToNiceTicks) {
  SvgPlot plot(knownFrame());
  plot.addPoints("p", {0.3, 9.7}, {-1.2, 3.7}, "red");
  EXPECT_DOUBLE_EQ(plot.xRange().min, 0.0);
  EXPECT_DOUBLE_EQ(plot.xRange().max, 10.0);
  EXPECT_DOUBLE_EQ(plot.yRange().min, -2.0);
  EXPECT_DOUBLE_EQ(plot.yRange().max, 4.0);
  // (9.7, 3.7) → x 60 + 0.97·320 = 370.4, y 30 + (4 − 3.7)/6·220 = 41.
  EXPECT_NE(plot.render("p").find("<circle cx=\"370.40\" cy=\"41.00\""), std::string::npos);
}

TEST(SvgPlot, EqualAspectGivesBothAxesTheSameScale) {
  SvgPlot plot(knownFrame());
  plot.setEqualAspect(true);
  plot.addLine("", {0.0, 10.0}, {0.0, 1.0}, "blue");
  const AxisRange x = plot.xRange();
  const AxisRange y = plot.yRange();
  EXPECT_NEAR((x.max - x.min) / 320.0, (y.max - y.min) / 220.0, 1e-12);
  EXPECT_DOUBLE_EQ(x.max - x.min, 10.0);  // the wider axis keeps its nice range
  EXPECT_NEAR(0.5 * (y.min + y.max), 0.5, 1e-12);
  EXPECT_NEAR(plot.pixelX(1.0) - plot.pixelX(0.0), plot.pixelY(0.0) - plot.pixelY(1.0), 1e-9);
}

TEST(SvgPlot, NonFinitePointsBreakTheLine) {
  SvgPlot plot(knownFrame());
  plot.addLine("", {0.0, 1.0, NAN, 2.0, 3.0}, {0.0, 1.0, 1.0, 2.0, 3.0}, "blue");
  EXPECT_EQ(count(plot.render("b"), "<polyline"), 2U);
}

TEST(SvgPlot, PointsWithinHalfAPixelOfTheLastVertexAreNotDrawnButTheEndIs) {
  SvgPlot plot(knownFrame());
  plot.setXRange({0.0, 10.0});
  plot.setYRange({0.0, 5.0});
  std::vector<double> x, y;
  for (int i = 0; i <= 10000; ++i) {  // 0.032 px apart
    x.push_back(i * 1e-3);
    y.push_back(0.0);
  }
  SvgPlot line = plot;
  line.addLine("", x, y, "blue");
  const std::string dense = line.render("dense");
  const std::size_t begin = dense.find("points=\"");
  ASSERT_NE(begin, std::string::npos);
  const std::string points = dense.substr(begin + 8, dense.find('"', begin + 8) - begin - 8);
  EXPECT_EQ(points.rfind("60.00,250.00 ", 0), 0U);
  EXPECT_EQ(points.substr(points.size() - 14), " 380.00,250.00");
  const auto vertices = std::count(points.begin(), points.end(), ',');
  EXPECT_GE(vertices, 320);  // one at least every pixel of the 320 px
  EXPECT_LE(vertices, 700);  // not 10001
  SvgPlot dots = plot;
  dots.addPoints("", x, y, "red");
  const auto circles = count(dots.render("dots"), "<circle");
  EXPECT_GE(circles, 320U);
  EXPECT_LE(circles, 700U);
}

TEST(SvgPlot, EscapesTextAndRendersBars) {
  SvgPlot plot(knownFrame());
  plot.setXRange({0.0, 10.0});
  plot.setYRange({0.0, 5.0});
  plot.addBar(1.0, 3.0, 1.0, 2.0, "#abc", "a < b & c");
  const std::string svg = plot.render("bars");
  // x 60 + 32 = 92 .. 156, y 30 + 3/5·220 = 162 .. 206.
  EXPECT_NE(svg.find("<rect x=\"92.00\" y=\"162.00\" width=\"64.00\" height=\"44.00\""),
            std::string::npos)
      << svg;
  EXPECT_NE(svg.find("a &lt; b &amp; c"), std::string::npos);
}

TEST(Base64, StandardAlphabetWithPadding) {
  const auto b64 = [](const std::string& s) {
    return log::encodeBase64(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  };
  EXPECT_EQ(b64("Man"), "TWFu");
  EXPECT_EQ(b64("Ma"), "TWE=");
  EXPECT_EQ(b64("M"), "TQ==");
  EXPECT_EQ(b64(""), "");
}

std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}

TEST(GrayPng, HeaderAndPixelsDecode) {
  const std::vector<std::uint8_t> png = encodeGrayPng({0.0F, 0.5F, 1.0F, 1.0F, -3.0F, NAN}, 2, 3);
  ASSERT_GT(png.size(), 33U);
  EXPECT_EQ(std::vector<std::uint8_t>(png.begin(), png.begin() + 8),
            (std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'}));
  EXPECT_EQ(be32(png, 8), 13U);  // IHDR length
  EXPECT_EQ(std::string(png.begin() + 12, png.begin() + 16), "IHDR");
  EXPECT_EQ(be32(png, 16), 3U);  // width
  EXPECT_EQ(be32(png, 20), 2U);  // height
  EXPECT_EQ(png[24], 8);         // bit depth
  EXPECT_EQ(png[25], 0);         // gray
  // The IHDR's CRC covers its type and data.
  EXPECT_EQ(be32(png, 29), static_cast<std::uint32_t>(crc32(0L, png.data() + 12, 17)));
  const std::uint32_t idat_size = be32(png, 33);
  ASSERT_EQ(std::string(png.begin() + 37, png.begin() + 41), "IDAT");
  std::vector<std::uint8_t> raw(8);
  uLongf raw_size = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &raw_size, png.data() + 41, idat_size), Z_OK);
  ASSERT_EQ(raw_size, 8U);  // 2 rows of (filter byte + 3 pixels)
  EXPECT_EQ(raw, (std::vector<std::uint8_t>{0, 0, 128, 255, 0, 255, 0, 0}));
  EXPECT_TRUE(encodeGrayPng({1.0F}, 2, 3).empty());  // wrong size
}

TEST(SvgPlot, HeatMapIsAnInlinePngOverItsDataRectangle) {
  SvgPlot plot(knownFrame());
  HeatMap map;
  map.rows = 2;
  map.columns = 2;
  map.x = {0.0, 10.0};
  map.y = {0.0, 5.0};
  map.values = {0.0F, 1.0F, 0.5F, 0.25F};
  plot.setHeatMap(map);
  const std::string svg = plot.render("h");
  EXPECT_NE(svg.find("<image class=\"heat-map\" x=\"60.00\" y=\"30.00\" width=\"320.00\" "
                     "height=\"220.00\""),
            std::string::npos)
      << svg;
  EXPECT_NE(svg.find("href=\"data:image/png;base64,iVBORw0KGgo"), std::string::npos);
}

/// The gray pixels (rows of columns) of the first inline PNG in \a svg (encodeGrayPng's
/// layout: one IDAT, filter 0 on every row).
std::vector<std::vector<int>> heatMapPixels(const std::string& svg) {
  const std::string key = "data:image/png;base64,";
  const std::size_t at = svg.find(key);
  if (at == std::string::npos) {
    return {};
  }
  const std::size_t begin = at + key.size();
  const std::vector<std::uint8_t> png =
      log::decodeBase64(svg.substr(begin, svg.find('"', begin) - begin))
          .value_or(std::vector<std::uint8_t>{});
  const std::uint32_t width = be32(png, 16);
  const std::uint32_t height = be32(png, 20);
  std::vector<std::uint8_t> raw((width + 1) * height);
  uLongf raw_size = raw.size();
  if (uncompress(raw.data(), &raw_size, png.data() + 41, be32(png, 33)) != Z_OK) {
    return {};
  }
  std::vector<std::vector<int>> rows(height, std::vector<int>(width));
  for (std::uint32_t r = 0; r < height; ++r) {
    for (std::uint32_t c = 0; c < width; ++c) {
      rows[r][c] = raw[r * (width + 1) + 1 + c];
    }
  }
  return rows;
}

TEST(LikelihoodPlot, VectorsArePlacedAtTheirDistanceNormalisedWithTheirPeakWhite) {
  // Shift vectors S(−3) … S(3) at 0, 8, 9 and 10 m: the first peaks at s = +2, the others at
  // s = −1 (one of them with a NaN). Four distance bins of 2.5 m: the vector at 0 m fills the
  // first, the bins at 2.5 and 5 m have none and repeat it, the last holds the other three.
  const auto vector = [](double distance_m, int peak) {
    ShiftSample v;
    v.distance_m = distance_m;
    v.first_index = -3;
    for (int s = -3; s <= 3; ++s) {
      v.values.push_back(s == peak ? 10.0F : 2.0F + 0.1F * static_cast<float>(s));
    }
    return v;
  };
  std::vector<ShiftSample> vectors{vector(0.0, 2), vector(8.0, -1), vector(9.0, -1),
                                   vector(10.0, -1)};
  vectors[2].values[6] = NAN;
  vectors.push_back(ShiftSample{});  // no values: left out
  const auto plot = likelihoodPlot("S", vectors, {0.0, 8.0, 9.0, 10.0}, {2.0, -1.0, -1.0, -1.0});
  ASSERT_TRUE(plot);
  EXPECT_DOUBLE_EQ(plot->xRange().min, 0.0);
  EXPECT_DOUBLE_EQ(plot->xRange().max, 10.0);
  EXPECT_DOUBLE_EQ(plot->yRange().min, -3.5);
  EXPECT_DOUBLE_EQ(plot->yRange().max, 3.5);
  const std::string svg = plot->render("l");
  EXPECT_NE(svg.find("replay distance (m)"), std::string::npos);
  EXPECT_NE(svg.find("shift s (columns, + = left)"), std::string::npos);
  EXPECT_EQ(count(svg, "<circle"), 4U) << "the selected shifts";
  const std::vector<std::vector<int>> pixels = heatMapPixels(svg);
  ASSERT_EQ(pixels.size(), 7U);  // rows: s = 3 (top) … −3
  ASSERT_EQ(pixels[0].size(), 4U);
  for (int c = 0; c < 4; ++c) {
    const int peak_row = c < 3 ? 3 - 2 : 3 - (-1);
    for (int r = 0; r < 7; ++r) {
      if (r == peak_row) {
        EXPECT_EQ(pixels[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)], 255)
            << "column " << c;
      } else {
        EXPECT_LT(pixels[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)], 40)
            << "column " << c << " row " << r;
      }
    }
  }
  EXPECT_FALSE(likelihoodPlot("S", {ShiftSample{}}, {}, {}));
}

}  // namespace
}  // namespace divsnav::review
