#include "divsnav/core/divs_stream.h"

#include <algorithm>
#include <cstring>
#include <span>
#include <vector>

#include "box_downscale.h"
#include "difference_kernels.h"
#include "divsnav/core/column_remap.h"

namespace divsnav::core {
namespace {

// Rows ahead of the one being differenced that DivsStream::push() asks the cache for. The frame
// comes from memory (a camera's DMA'd buffer); with the hardware prefetcher alone the loads
// stall at each new line, most of all the remap's copies, which have no other work to overlap
// with (divs-bench's UpdateStabilised and Update measure both paths).
constexpr int kPrefetchRows = 4;

// Asks the cache for one row of \a width bytes (a hint: no effect on any result).
void prefetchRow(const std::uint8_t* row, int width) {
  for (int c = 0; c < width; c += 64) {
    __builtin_prefetch(row + c);
  }
}

// Bytes of D histogrammed per run of the scatter loop: a few rows, well within L1.
constexpr int kBlockBytes = 2048;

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
  // The whole difference image is kept only for the change image; otherwise the upper rows
  // (for the per-column counts of B once T is known) and one row for the rest.
  block_rows_ = std::max(1, kBlockBytes / width_);
  difference_.assign(
      keep_change_image_ ? pixels : static_cast<std::size_t>(upper_rows_ + block_rows_) * width_,
      0);
  column_counts_.assign(static_cast<std::size_t>(width_), 0);
  remapped_row_.assign(static_cast<std::size_t>(width_), 0);
  remapped_.assign(
      downscale_ > 1 ? static_cast<std::size_t>(width) * static_cast<std::size_t>(height) : 0, 0);
  bin_begin_.resize(static_cast<std::size_t>(bins_) + 1);
  for (int j = 0; j <= bins_; ++j) {
    bin_begin_[static_cast<std::size_t>(j)] =
        static_cast<int>(static_cast<long long>(j) * width_ / bins_);
  }
  if (!setSimdLevel(simd_level_)) {
    setSimdLevel(SimdLevel::kPortable);
  }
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

bool DivsStream::setSimdLevel(SimdLevel level) {
  if (!simdLevelSupported(level)) {
    return false;
  }
  simd_level_ = level;
  kernels_ = &differenceKernels(level);
  return true;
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
  boxDownscale(frame, downscale_, 0, width_, height_, scaled_.data());
  return scaled_.data();
}

bool DivsStream::push(const ImageView& frame) {
  return push(frame, nullptr);
}

bool DivsStream::push(const ImageView& frame, const ColumnRemap& remap) {
  return push(frame, &remap);
}

bool DivsStream::push(const ImageView& frame, const ColumnRemap* remap) {
  if (!accepts(frame) ||
      (remap != nullptr && (remap->width() != frame.width || remap->height() != frame.height))) {
    ++refused_frames_;  // never estimated from: the stream is unchanged
    return false;
  }
  const std::uint8_t* current = frame.data;
  std::ptrdiff_t stride = frame.stride_bytes;
  // The remapped rows: each differenced from the frame's row by the remap itself
  // (ColumnRemap::differenceRow(); the first frame's are written into an L1-resident row), or,
  // before a downscale (which reads several input rows at once), the whole remapped frame.
  const ColumnRemap* row_remap = remap;
  if (downscale_ > 1) {
    ImageView input = frame;
    if (remap != nullptr) {
      for (int y = 0; y < input_height_; ++y) {
        remap->remapRow(frame.row(y),
                        remapped_.data() + static_cast<std::ptrdiff_t>(y) * input_width_);
      }
      input = ImageView{remapped_.data(), input_width_, input_height_, input_width_};
    }
    current = downscaled(input);
    stride = width_;
    row_remap = nullptr;
  }
  const auto width = static_cast<std::size_t>(width_);
  // Row r of the input (with a row remap, the frame itself: it is never downscaled), the rows
  // kPrefetchRows ahead asked for.
  const auto input_row = [&](int r) {
    if (r + kPrefetchRows < height_) {
      prefetchRow(current + (r + kPrefetchRows) * stride, width_);
    }
    return current + r * stride;
  };
  // Row r of the (remapped) current frame.
  const auto current_row = [&](int r) -> const std::uint8_t* {
    const std::uint8_t* in = input_row(r);
    if (row_remap == nullptr) {
      return in;
    }
    row_remap->remapRow(in, remapped_row_.data());
    return remapped_row_.data();
  };

  if (!have_previous_) {
    for (int r = 0; r < height_; ++r) {
      std::memcpy(previous_.data() + r * width, current_row(r), width);
    }
    have_previous_ = true;
    return ready();
  }

  // One pass: D = |I_{k−1} − I_k| row by row, fused with the copy of I_k into the
  // previous-frame buffer, each row histogrammed while it is in L1 (the upper half, plus the
  // lower half when Otsu's region is the full image). The upper rows' D is kept for the count
  // of B once T is known.
  const bool full_region = region_ == OtsuRegion::kFull;
  const int rows = full_region || keep_change_image_ || sample_step_ > 0 ? height_ : upper_rows_;
  alignas(64) std::uint32_t sub[8][256] = {};
  // Rows go in blocks of about kBlockBytes, never across the upper half's end: each block's D
  // is histogrammed while it is in L1, in one run of the scatter loop.
  for (int r0 = 0; r0 < rows;) {
    const int end = r0 < upper_rows_ ? upper_rows_ : rows;
    const int r1 = std::min(r0 + block_rows_, end);
    const bool kept = keep_change_image_ || r0 < upper_rows_;
    std::uint8_t* block =
        difference_.data() + static_cast<std::size_t>(kept ? r0 : upper_rows_) * width;
    for (int r = r0; r < r1; ++r) {
      std::uint8_t* d = block + static_cast<std::size_t>(r - r0) * width;
      if (row_remap != nullptr) {  // remapped and differenced in one pass
        row_remap->differenceRow(input_row(r), previous_.data() + r * width, d);
      } else {
        kernels_->difference(input_row(r), previous_.data() + r * width, d, width);
      }
      if (sample_step_ > 0 && r % sample_step_ == 0) {
        std::uint8_t* out = sampled_difference_.data() +
                            static_cast<std::size_t>(r / sample_step_) * sampled_width_;
        for (int c = 0; c < sampled_width_; ++c) {
          out[c] = d[static_cast<std::ptrdiff_t>(c) * sample_step_];
        }
      }
    }
    if (r0 < upper_rows_ || full_region) {
      histogramInto(block, static_cast<std::size_t>(r1 - r0) * width, sub);
    }
    r0 = r1;
  }
  // Rows beyond the region are never read, so their previous-frame copy is not kept.
  std::uint64_t total = 0;
  for (std::size_t v = 0; v < 256; ++v) {
    histogram_[v] = sub[0][v] + sub[1][v] + sub[2][v] + sub[3][v] + sub[4][v] + sub[5][v] +
                    sub[6][v] + sub[7][v];
    total += histogram_[v];
  }

  // Eq. 5. An all-zero difference has no "change" class: B = 0 (Otsu is not run).
  const bool empty = histogram_[0] == total;
  const std::uint8_t threshold = empty ? std::uint8_t{255} : otsuThreshold(histogram_);
  last_threshold_ = empty ? std::uint8_t{0} : threshold;
  last_difference_empty_ = empty;

  // Per-bin counts of B = [D > T]: per column over the upper rows (one vector pass over the
  // cache-resident D), then each bin's columns summed. Nothing is above T = 255.
  std::fill(column_counts_.begin(), column_counts_.end(), std::uint16_t{0});
  if (!empty) {
    kernels_->count_above(difference_.data(), width, static_cast<std::size_t>(upper_rows_),
                          threshold, column_counts_.data());
  }
  std::uint32_t* slot = ring_.data() + static_cast<std::size_t>(ring_head_) * bins_;
  for (int j = 0; j < bins_; ++j) {
    std::uint32_t count = 0;
    for (int c = bin_begin_[static_cast<std::size_t>(j)];
         c < bin_begin_[static_cast<std::size_t>(j) + 1]; ++c) {
      count += column_counts_[static_cast<std::size_t>(c)];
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
