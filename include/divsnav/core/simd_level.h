#pragma once

#include <optional>
#include <string_view>

namespace divsnav::core {

/// \brief The vector instruction set the per-pixel kernels (difference, change counts) are
/// compiled for. Every level computes exactly the same results; only the speed differs.
enum class SimdLevel {
  kPortable,  ///< plain loops the compiler vectorises for the build's baseline (SSE2, NEON)
  kAvx2,      ///< x86-64 AVX2
  kAvx512,    ///< x86-64 AVX-512F, BW, DQ and VL
};

/// \brief Lower-case name: "portable", "avx2", "avx512".
const char* toString(SimdLevel level);
/// \brief The level named \a name (toString()'s names); std::nullopt for any other name.
std::optional<SimdLevel> simdLevelFromString(std::string_view name);

/// \brief True when this CPU (and this build's architecture) can run \a level. kPortable
/// always can. Real-time safe once called once (the CPU is probed on the first call).
bool simdLevelSupported(SimdLevel level);

/// \brief The level every DivsStream starts with: kAvx2 where the CPU has it, else kPortable.
/// kAvx512 is used only when asked for (DivsStream::setSimdLevel()): on AMD Zen 4 it is no
/// faster than AVX2 (divs-bench's UpdateAvx512), the scatter into histograms being scalar.
SimdLevel defaultSimdLevel();

/// \brief The widest level this CPU runs: kAvx512 where it has AVX-512F, BW, DQ and VL, else
/// defaultSimdLevel(). GroundProfile and ShiftEstimator start with it: the floor grid's running
/// sums, gathers and projection and WINC's dot products are vector work that 512-bit registers
/// halve (divs-bench's GroundGrid, ReplayStepVisual), where the stream's update is a byte
/// scatter into histograms that they do not speed up.
SimdLevel widestSimdLevel();

}  // namespace divsnav::core
