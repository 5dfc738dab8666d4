#pragma once

// The published implementation's way, as a test oracle: every change vector recomputed from
// scratch with OpenCV — the w differences, Otsu (cv::threshold THRESH_OTSU) and the mean —
// following eqs. 4–8 literally. Independent of the streaming code under test.

#include <cstdint>
#include <deque>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "divsnav/core/params.h"

namespace divsnav::test {

struct ReferenceResult {
  std::vector<std::uint32_t> totals;  // Σ over the last w binary images and the bin
  std::vector<float> vector;          // v_j = float(double(total_j) / w)
  cv::Mat counts;                     // per-pixel Σ B over the whole image (CV_32S)
};

/// \brief Binary image of eq. 5 for frames a, b (whole image), with OpenCV's Otsu computed on
/// the configured region.
inline cv::Mat referenceBinary(const cv::Mat& a, const cv::Mat& b, core::OtsuRegion region) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Mat otsu_input = region == core::OtsuRegion::kFull ? d : d.rowRange(0, d.rows / 2);
  cv::Mat ignored;
  const double t = cv::threshold(otsu_input, ignored, 0, 1, cv::THRESH_BINARY | cv::THRESH_OTSU);
  cv::Mat binary;
  cv::threshold(d, binary, t, 1, cv::THRESH_BINARY);
  return binary;
}

/// \brief Change vector of the last w+1 frames (eqs. 6, 8), from scratch.
inline ReferenceResult referenceChangeVector(const std::deque<cv::Mat>& frames, int w, int d,
                                             core::OtsuRegion region) {
  const int n = frames.front().cols;
  const int m = frames.front().rows;
  cv::Mat counts = cv::Mat::zeros(m, n, CV_32S);
  for (std::size_t l = frames.size() - static_cast<std::size_t>(w); l < frames.size(); ++l) {
    cv::Mat binary;
    referenceBinary(frames[l - 1], frames[l], region).convertTo(binary, CV_32S);
    counts += binary;
  }
  ReferenceResult result;
  result.counts = counts;
  result.totals.assign(static_cast<std::size_t>(d), 0);
  result.vector.assign(static_cast<std::size_t>(d), 0.0F);
  for (int j = 0; j < d; ++j) {
    const int c0 = j * n / d;
    const int c1 = (j + 1) * n / d;
    const cv::Mat bin = counts(cv::Range(0, m / 2), cv::Range(c0, c1));
    const auto total = static_cast<std::uint32_t>(cv::sum(bin)[0]);
    result.totals[static_cast<std::size_t>(j)] = total;
    result.vector[static_cast<std::size_t>(j)] = static_cast<float>(static_cast<double>(total) / w);
  }
  return result;
}

}  // namespace divsnav::test
