#include "divsnav/core/column_remap.h"

#include <cstddef>
#include <cstring>

#include "difference_kernels.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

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

bool ColumnRemap::setSimdLevel(SimdLevel level) {
  if (!simdLevelSupported(level)) {
    return false;
  }
  simd_level_ = level;
  return true;
}

void ColumnRemap::gatherRun(const Run& run, const int* source, const std::uint8_t* in,
                            std::uint8_t* out) {
  // Gathered runs hold no black column (black columns form their own runs).
  for (int u = run.begin; u < run.begin + run.length; ++u) {
    out[u] = in[source[u]];
  }
}

void ColumnRemap::remapRow(const std::uint8_t* in, std::uint8_t* out) const {
#if defined(__x86_64__)
  if (simd_level_ != SimdLevel::kPortable) {
    remapRowAvx2(in, out);
    return;
  }
#endif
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
        gatherRun(run, source, in, out);
        break;
    }
  }
}

namespace {

// d = |a − b| of bytes, then b = a: the difference kernels' operation on one pixel.
[[gnu::always_inline]] inline void differencePixel(std::uint8_t a, std::uint8_t& previous,
                                                   std::uint8_t& d) {
  const std::uint8_t b = previous;
  d = static_cast<std::uint8_t>(a > b ? a - b : b - a);
  previous = a;
}

}  // namespace

void ColumnRemap::differenceRow(const std::uint8_t* in, std::uint8_t* previous,
                                std::uint8_t* d) const {
#if defined(__x86_64__)
  if (simd_level_ != SimdLevel::kPortable) {
    differenceRowAvx2(in, previous, d);
    return;
  }
#endif
  // The portable difference kernel over each copied run (what the stream runs on a row).
  const DifferenceKernels& kernels = differenceKernels(SimdLevel::kPortable);
  const int* source = source_.data();
  for (int i = 0; i < run_count_; ++i) {
    const Run& run = runs_[static_cast<std::size_t>(i)];
    const auto length = static_cast<std::size_t>(run.length);
    switch (run.kind) {
      case RunKind::kCopy:
        kernels.difference(in + run.source, previous + run.begin, d + run.begin, length);
        break;
      case RunKind::kBlack:  // |0 − b| = b, then 0
        std::memcpy(d + run.begin, previous + run.begin, length);
        std::memset(previous + run.begin, 0, length);
        break;
      case RunKind::kGather:
        for (int u = run.begin; u < run.begin + run.length; ++u) {
          differencePixel(in[source[u]], previous[u], d[u]);
        }
        break;
    }
  }
}

#if defined(__x86_64__)
// NOLINTBEGIN(portability-simd-intrinsics): a copy of 16 … 640 bytes whose length is only known
// at run time; inline moves, the last one overlapping the one before (a copy may be repeated).
namespace {

[[gnu::target("avx2"), gnu::always_inline]] inline void copyAvx2(const std::uint8_t* from,
                                                                 std::uint8_t* to,
                                                                 std::size_t length) {
  if (length >= 32) {
    std::size_t k = 0;
    for (; k + 32 <= length; k += 32) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + k),
                          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(from + k)));
    }
    if (k < length) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + length - 32),
                          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(from + length - 32)));
    }
  } else if (length >= 16) {
    const __m128i head = _mm_loadu_si128(reinterpret_cast<const __m128i*>(from));
    const __m128i tail = _mm_loadu_si128(reinterpret_cast<const __m128i*>(from + length - 16));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(to), head);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(to + length - 16), tail);
  } else {
    for (std::size_t k = 0; k < length; ++k) {
      to[k] = from[k];
    }
  }
}

[[gnu::target("avx2"), gnu::always_inline]] inline void blackAvx2(std::uint8_t* to,
                                                                  std::size_t length) {
  const __m256i zero = _mm256_setzero_si256();
  if (length >= 32) {
    std::size_t k = 0;
    for (; k + 32 <= length; k += 32) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + k), zero);
    }
    if (k < length) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + length - 32), zero);
    }
  } else {
    for (std::size_t k = 0; k < length; ++k) {
      to[k] = 0;
    }
  }
}

// |a − b| of unsigned bytes.
[[gnu::target("avx2"), gnu::always_inline]] inline __m256i absDiffAvx2(__m256i a, __m256i b) {
  return _mm256_or_si256(_mm256_subs_epu8(a, b), _mm256_subs_epu8(b, a));
}
[[gnu::target("avx2"), gnu::always_inline]] inline __m128i absDiffSse(__m128i a, __m128i b) {
  return _mm_or_si128(_mm_subs_epu8(a, b), _mm_subs_epu8(b, a));
}

// differencePixel() over \a length ≥ 16 pixels whose current values are \a from[0 … length):
// 32 at a time, the last step overlapping the one before. The last step's inputs are loaded
// before anything is stored, so the overlapped pixels get the same d and previous as the whole
// steps gave them (previous has been overwritten there by then).
[[gnu::target("avx2"), gnu::always_inline]] inline void differenceRunAvx2(const std::uint8_t* from,
                                                                          std::uint8_t* previous,
                                                                          std::uint8_t* d,
                                                                          std::size_t length) {
  if (length >= 32) {
    const __m256i last_in =
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(from + length - 32));
    const __m256i last_previous =
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(previous + length - 32));
    std::size_t k = 0;
    for (; k + 32 <= length; k += 32) {
      const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(from + k));
      const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(previous + k));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + k), absDiffAvx2(a, b));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(previous + k), a);
    }
    if (k < length) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + length - 32),
                          absDiffAvx2(last_in, last_previous));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(previous + length - 32), last_in);
    }
  } else {
    const __m128i first_in = _mm_loadu_si128(reinterpret_cast<const __m128i*>(from));
    const __m128i first_previous = _mm_loadu_si128(reinterpret_cast<const __m128i*>(previous));
    const __m128i last_in = _mm_loadu_si128(reinterpret_cast<const __m128i*>(from + length - 16));
    const __m128i last_previous =
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(previous + length - 16));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(d), absDiffSse(first_in, first_previous));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(previous), first_in);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(d + length - 16),
                     absDiffSse(last_in, last_previous));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(previous + length - 16), last_in);
  }
}

}  // namespace

void ColumnRemap::differenceRowAvx2(const std::uint8_t* in, std::uint8_t* previous,
                                    std::uint8_t* d) const {
  const int* source = source_.data();
  for (int i = 0; i < run_count_; ++i) {
    const Run& run = runs_[static_cast<std::size_t>(i)];
    const auto length = static_cast<std::size_t>(run.length);
    switch (run.kind) {
      case RunKind::kCopy:  // at least kMinCopyRun = 16 columns
        differenceRunAvx2(in + run.source, previous + run.begin, d + run.begin, length);
        break;
      case RunKind::kBlack:  // |0 − b| = b, then 0
        copyAvx2(previous + run.begin, d + run.begin, length);
        blackAvx2(previous + run.begin, length);
        break;
      case RunKind::kGather:
        for (int u = run.begin; u < run.begin + run.length; ++u) {
          differencePixel(in[source[u]], previous[u], d[u]);
        }
        break;
    }
  }
}

void ColumnRemap::remapRowAvx2(const std::uint8_t* in, std::uint8_t* out) const {
  const int* source = source_.data();
  for (int i = 0; i < run_count_; ++i) {
    const Run& run = runs_[static_cast<std::size_t>(i)];
    const auto length = static_cast<std::size_t>(run.length);
    switch (run.kind) {
      case RunKind::kCopy:
        copyAvx2(in + run.source, out + run.begin, length);
        break;
      case RunKind::kBlack:
        blackAvx2(out + run.begin, length);
        break;
      case RunKind::kGather:
        gatherRun(run, source, in, out);
        break;
    }
  }
}
// NOLINTEND(portability-simd-intrinsics)
#endif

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
