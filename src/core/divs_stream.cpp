#include "divsnav/core/divs_stream.h"

#include <algorithm>
#include <cstring>
#include <span>
#include <vector>

namespace divsnav::core {
namespace {

// |a − b| of one row into \a difference while the current row replaces the previous one.
// Plain loops over bytes that GCC vectorises at -O2 (-ftree-vectorize is on from GCC 12).
void differenceRow(const std::uint8_t* current, std::uint8_t* previous, std::uint8_t* difference,
                   int width) {
  for (int c = 0; c < width; ++c) {
    const std::uint8_t a = current[c];
    const std::uint8_t b = previous[c];
    difference[c] = static_cast<std::uint8_t>(a > b ? a - b : b - a);
    previous[c] = a;
  }
}

// Adds one row of levels to four interleaved sub-histograms: consecutive equal levels (common
// in difference images) would otherwise serialise on the same counter's store-to-load latency.
void histogramRow(const std::uint8_t* levels, int width, std::uint32_t (&sub)[4][256]) {
  int c = 0;
  for (; c + 4 <= width; c += 4) {
    ++sub[0][levels[c]];
    ++sub[1][levels[c + 1]];
    ++sub[2][levels[c + 2]];
    ++sub[3][levels[c + 3]];
  }
  for (; c < width; ++c) {
    ++sub[0][levels[c]];
  }
}

// Adds one row of the upper half to the per-bin histograms. Four columns a quarter of the row
// apart are processed together: they fall in different bins, so the four increments are
// independent even where consecutive levels repeat (as interleaved sub-histograms are).
void binHistogramRow(const std::uint8_t* levels, int width, const std::uint32_t* bin_offsets,
                     std::uint32_t* bin_histograms) {
  const std::ptrdiff_t quarter = width / 4;
  const std::uint8_t* l0 = levels;
  const std::uint8_t* l1 = levels + quarter;
  const std::uint8_t* l2 = levels + 2 * quarter;
  const std::uint8_t* l3 = levels + 3 * quarter;
  const std::uint32_t* o0 = bin_offsets;
  const std::uint32_t* o1 = bin_offsets + quarter;
  const std::uint32_t* o2 = bin_offsets + 2 * quarter;
  const std::uint32_t* o3 = bin_offsets + 3 * quarter;
  for (std::ptrdiff_t c = 0; c < quarter; ++c) {
    ++bin_histograms[o0[c] + l0[c]];
    ++bin_histograms[o1[c] + l1[c]];
    ++bin_histograms[o2[c] + l2[c]];
    ++bin_histograms[o3[c] + l3[c]];
  }
  for (std::ptrdiff_t c = 4 * quarter; c < width; ++c) {
    ++bin_histograms[bin_offsets[c] + levels[c]];
  }
}

// The change image's counts Σ B over the last w binary images, B = [D > T]: the ring slot
// \a head's image B leaves, the new one takes its place (the full image or its samples).
void updateChangeCounts(std::span<const std::uint8_t> difference, std::uint8_t threshold, int head,
                        std::vector<std::uint8_t>& binary_ring, std::vector<std::uint8_t>& counts) {
  const std::size_t pixels = counts.size();
  std::uint8_t* binary = binary_ring.data() + static_cast<std::size_t>(head) * pixels;
  std::uint8_t* change = counts.data();
  const std::uint8_t* d = difference.data();
  for (std::size_t i = 0; i < pixels; ++i) {
    const auto b = static_cast<std::uint8_t>(d[i] > threshold ? 1 : 0);
    change[i] = static_cast<std::uint8_t>(change[i] + b - binary[i]);
    binary[i] = b;
  }
}

}  // namespace

std::optional<std::string> DivsStream::configure(const DivsParams& params, int width, int height,
                                                 bool keep_change_image, BinnedRows binned) {
  if (auto error = validateForImage(params, width, height)) {
    return error;
  }
  input_width_ = width;
  input_height_ = height;
  downscale_ = params.downscale;
  width_ = width / downscale_;
  height_ = height / downscale_;
  upper_rows_ = binned == BinnedRows::kAll ? height_ : height_ / 2;
  bins_ = params.bins;
  window_frames_ = params.window_frames;
  region_ = params.otsu_region;
  keep_change_image_ = keep_change_image;
  refused_frames_ = 0;

  const auto pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  previous_.assign(pixels, 0);
  scaled_.assign(downscale_ > 1 ? pixels : 0, 0);
  // The whole difference image is kept only for the change image; otherwise one row suffices.
  difference_.assign(keep_change_image_ ? pixels : static_cast<std::size_t>(width_), 0);
  bin_offsets_.resize(static_cast<std::size_t>(width_));
  for (int j = 0; j < bins_; ++j) {
    const int c0 = static_cast<int>(static_cast<long long>(j) * width_ / bins_);
    const int c1 = static_cast<int>(static_cast<long long>(j + 1) * width_ / bins_);
    for (int c = c0; c < c1; ++c) {
      bin_offsets_[static_cast<std::size_t>(c)] = static_cast<std::uint32_t>(j) * 256U;
    }
  }
  bin_histograms_.assign(static_cast<std::size_t>(bins_) * 256U, 0);
  ring_.assign(static_cast<std::size_t>(window_frames_) * static_cast<std::size_t>(bins_), 0);
  totals_.assign(static_cast<std::size_t>(bins_), 0);
  change_vector_.assign(static_cast<std::size_t>(bins_), 0.0F);
  binary_ring_.assign(keep_change_image_ ? static_cast<std::size_t>(window_frames_) * pixels : 0,
                      0);
  change_counts_.assign(keep_change_image_ ? pixels : 0, 0);
  sampleChangeImage(0);
  return std::nullopt;
}

void DivsStream::sampleChangeImage(int step) {
  sample_step_ = std::max(step, 0);
  sampled_width_ = sample_step_ > 0 ? (width_ + sample_step_ - 1) / sample_step_ : 0;
  sampled_height_ = sample_step_ > 0 ? (height_ + sample_step_ - 1) / sample_step_ : 0;
  const auto pixels =
      static_cast<std::size_t>(sampled_width_) * static_cast<std::size_t>(sampled_height_);
  sampled_difference_.assign(pixels, 0);
  sampled_ring_.assign(static_cast<std::size_t>(window_frames_) * pixels, 0);
  sampled_counts_.assign(pixels, 0);
  reset();
}

void DivsStream::reset() {
  have_previous_ = false;
  binary_count_ = 0;
  ring_head_ = 0;
  last_threshold_ = 0;
  last_difference_empty_ = false;
  histogram_.fill(0);
  std::fill(ring_.begin(), ring_.end(), 0U);
  std::fill(totals_.begin(), totals_.end(), 0U);
  std::fill(change_vector_.begin(), change_vector_.end(), 0.0F);
  std::fill(binary_ring_.begin(), binary_ring_.end(), std::uint8_t{0});
  std::fill(change_counts_.begin(), change_counts_.end(), std::uint8_t{0});
  std::fill(sampled_ring_.begin(), sampled_ring_.end(), std::uint8_t{0});
  std::fill(sampled_counts_.begin(), sampled_counts_.end(), std::uint8_t{0});
}

const std::uint8_t* DivsStream::downscaled(const ImageView& frame) {
  const int f = downscale_;
  const int area = f * f;
  for (int y = 0; y < height_; ++y) {
    std::uint8_t* out = scaled_.data() + static_cast<std::size_t>(y) * width_;
    for (int x = 0; x < width_; ++x) {
      int sum = 0;
      for (int dy = 0; dy < f; ++dy) {
        const std::uint8_t* in = frame.row(y * f + dy) + static_cast<std::ptrdiff_t>(x) * f;
        for (int dx = 0; dx < f; ++dx) {
          sum += in[dx];
        }
      }
      out[x] = static_cast<std::uint8_t>((sum + area / 2) / area);
    }
  }
  return scaled_.data();
}

bool DivsStream::push(const ImageView& frame) {
  if (!accepts(frame)) {
    ++refused_frames_;  // never estimated from: the stream is unchanged
    return false;
  }
  const std::uint8_t* current = frame.data;
  std::ptrdiff_t stride = frame.stride_bytes;
  if (downscale_ > 1) {
    current = downscaled(frame);
    stride = width_;
  }
  const auto width = static_cast<std::size_t>(width_);

  if (!have_previous_) {
    for (int r = 0; r < height_; ++r) {
      std::memcpy(previous_.data() + r * width, current + r * stride, width);
    }
    have_previous_ = true;
    return ready();
  }

  // One pass: D = |I_{k−1} − I_k| row by row, fused with the copy of I_k into the
  // previous-frame buffer; upper-half rows go into per-bin histograms (the change vector's
  // bins), lower-half rows into the plain histogram when Otsu's region is the full image.
  const bool full_region = region_ == OtsuRegion::kFull;
  const int rows = full_region || keep_change_image_ || sample_step_ > 0 ? height_ : upper_rows_;
  std::fill(bin_histograms_.begin(), bin_histograms_.end(), 0U);
  alignas(64) std::uint32_t sub[4][256] = {};
  for (int r = 0; r < rows; ++r) {
    std::uint8_t* d = keep_change_image_ ? difference_.data() + r * width : difference_.data();
    differenceRow(current + r * stride, previous_.data() + r * width, d, width_);
    if (sample_step_ > 0 && r % sample_step_ == 0) {
      std::uint8_t* out =
          sampled_difference_.data() + static_cast<std::size_t>(r / sample_step_) * sampled_width_;
      for (int c = 0; c < sampled_width_; ++c) {
        out[c] = d[static_cast<std::ptrdiff_t>(c) * sample_step_];
      }
    }
    if (r < upper_rows_) {
      binHistogramRow(d, width_, bin_offsets_.data(), bin_histograms_.data());
    } else if (full_region) {
      histogramRow(d, width_, sub);
    }
  }
  // Rows beyond the region are never read, so their previous-frame copy is not kept.
  for (std::size_t v = 0; v < 256; ++v) {
    histogram_[v] = sub[0][v] + sub[1][v] + sub[2][v] + sub[3][v];
  }
  for (int j = 0; j < bins_; ++j) {
    const std::uint32_t* h = bin_histograms_.data() + static_cast<std::size_t>(j) * 256U;
    for (std::size_t v = 0; v < 256; ++v) {
      histogram_[v] += h[v];
    }
  }
  std::uint64_t total = 0;
  for (const auto count : histogram_) {
    total += count;
  }

  // Eq. 5. An all-zero difference has no "change" class: B = 0 (Otsu is not run).
  const bool empty = histogram_[0] == total;
  const std::uint8_t threshold = empty ? std::uint8_t{255} : otsuThreshold(histogram_);
  last_threshold_ = empty ? std::uint8_t{0} : threshold;
  last_difference_empty_ = empty;

  // Per-bin counts of B = [D > T]: the bin histograms' mass above T.
  std::uint32_t* slot = ring_.data() + static_cast<std::size_t>(ring_head_) * bins_;
  for (int j = 0; j < bins_; ++j) {
    const std::uint32_t* h = bin_histograms_.data() + static_cast<std::size_t>(j) * 256U;
    std::uint32_t count = 0;
    for (int v = threshold + 1; v < 256; ++v) {
      count += h[v];
    }
    totals_[static_cast<std::size_t>(j)] += count - slot[j];  // the oldest image leaves
    slot[j] = count;
  }

  if (keep_change_image_) {
    updateChangeCounts(difference_, threshold, ring_head_, binary_ring_, change_counts_);
  }
  if (sample_step_ > 0) {
    updateChangeCounts(sampled_difference_, threshold, ring_head_, sampled_ring_, sampled_counts_);
  }

  ring_head_ = ring_head_ + 1 == window_frames_ ? 0 : ring_head_ + 1;
  binary_count_ = std::min(binary_count_ + 1, window_frames_);
  const double w = window_frames_;
  for (int j = 0; j < bins_; ++j) {
    change_vector_[static_cast<std::size_t>(j)] =
        static_cast<ChangeValue>(static_cast<double>(totals_[static_cast<std::size_t>(j)]) / w);
  }
  return ready();
}

}  // namespace divsnav::core
