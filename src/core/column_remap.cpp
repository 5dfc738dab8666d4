#include "divsnav/core/column_remap.h"

#include <cstddef>
#include <cstring>

namespace divsnav::core {

void ColumnRemap::configure(int width, int height) {
  width_ = width > 0 ? width : 0;
  height_ = height > 0 ? height : 0;
  source_.assign(static_cast<std::size_t>(width_), -1);
  runs_.assign(static_cast<std::size_t>(width_), Run{});
  run_count_ = 0;
  output_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0);
}

bool ColumnRemap::setMap(std::span<const int> source) {
  if (source.size() != source_.size()) {
    return false;
  }
  for (int u = 0; u < width_; ++u) {
    const int s = source[static_cast<std::size_t>(u)];
    source_[static_cast<std::size_t>(u)] = s >= 0 && s < width_ ? s : -1;
  }
  // Maximal runs of black columns and of consecutive sources; copy runs too short to pay for
  // a memcpy join their neighbours' gathered columns.
  run_count_ = 0;
  int u = 0;
  while (u < width_) {
    const int s = source_[static_cast<std::size_t>(u)];
    int end = u + 1;
    RunKind kind = RunKind::kBlack;
    if (s < 0) {
      while (end < width_ && source_[static_cast<std::size_t>(end)] < 0) {
        ++end;
      }
    } else {
      while (end < width_ && source_[static_cast<std::size_t>(end)] == s + (end - u)) {
        ++end;
      }
      kind = end - u >= kMinCopyRun ? RunKind::kCopy : RunKind::kGather;
    }
    Run* last = run_count_ > 0 ? &runs_[static_cast<std::size_t>(run_count_ - 1)] : nullptr;
    if (kind == RunKind::kGather && last != nullptr && last->kind == RunKind::kGather) {
      last->length += end - u;
    } else {
      runs_[static_cast<std::size_t>(run_count_++)] = Run{kind, u, end - u, s};
    }
    u = end;
  }
  return true;
}

void ColumnRemap::remapRow(const std::uint8_t* in, std::uint8_t* out) const {
  const int* source = source_.data();
  for (int i = 0; i < run_count_; ++i) {
    const Run& run = runs_[static_cast<std::size_t>(i)];
    const auto length = static_cast<std::size_t>(run.length);
    switch (run.kind) {
      case RunKind::kCopy:
        std::memcpy(out + run.begin, in + run.source, length);
        break;
      case RunKind::kBlack:
        std::memset(out + run.begin, 0, length);
        break;
      case RunKind::kGather:
        // Gathered runs hold no black column (black columns form their own runs).
        for (int u = run.begin; u < run.begin + run.length; ++u) {
          out[u] = in[source[u]];
        }
        break;
    }
  }
}

ImageView ColumnRemap::apply(const ImageView& frame) {
  if (!frame.valid() || frame.width != width_ || frame.height != height_) {
    return ImageView{};
  }
  for (int y = 0; y < height_; ++y) {
    remapRow(frame.row(y), output_.data() + static_cast<std::ptrdiff_t>(y) * width_);
  }
  return ImageView{output_.data(), width_, height_, width_};
}

}  // namespace divsnav::core
