#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "divsnav/sim/world_types.h"

namespace divsnav::sim {

/// \brief A square, power-of-two, 8-bit gray texture with its full mip pyramid.
///
/// Level 0 is size() x size() texels; level k is size() >> k, down to 1 x 1, each the 2x2 box
/// average of the previous one. Sampling wraps (the texture tiles). Immutable once built;
/// sampling is allocation-free, lock-free and safe from any number of threads.
class Texture {
 public:
  Texture() = default;

  /// \brief Builds a texture from \a texels (size_px * size_px, row-major).
  /// \param[in] log2_size size_px = 1 << log2_size, 1..12.
  /// \return nullopt when log2_size is out of range or texels has the wrong size.
  [[nodiscard]] static std::optional<Texture> fromTexels(int log2_size,
                                                         std::vector<std::uint8_t> texels);

  /// \brief Edge length of level 0, texels.
  [[nodiscard]] int size() const { return 1 << log2_size_; }
  /// \brief log2 of size().
  [[nodiscard]] int log2Size() const { return log2_size_; }
  /// \brief Number of mip levels (log2Size() + 1).
  [[nodiscard]] int levels() const { return log2_size_ + 1; }
  /// \brief Mean texel value of level 0.
  [[nodiscard]] std::uint8_t mean() const { return mean_; }

  /// \brief Texel (u, v) of mip \a level; u, v are wrapped into the level's size.
  [[nodiscard]] std::uint8_t texel(int level, int u, int v) const {
    const int l2 = log2_size_ - level;
    const int mask = (1 << l2) - 1;
    return data_[offsets_[static_cast<std::size_t>(level)] +
                 static_cast<std::size_t>(((v & mask) << l2) | (u & mask))];
  }
  /// \brief First texel of mip \a level (row-major, (size() >> level)^2 texels).
  [[nodiscard]] const std::uint8_t* levelData(int level) const {
    return data_.data() + offsets_[static_cast<std::size_t>(level)];
  }

 private:
  int log2_size_ = 0;
  std::uint8_t mean_ = 0;
  std::array<std::size_t, 13> offsets_{};
  std::vector<std::uint8_t> data_;
};

/// \brief Texture scale of a material: texels of level 0 per metre of surface.
[[nodiscard]] double materialTexelsPerMetre(Material material);

/// \brief One texture per Material, either procedural or made from photographs.
///
/// Immutable once built; shared (std::shared_ptr<const TextureSet>) by a World and the
/// Renderers drawing it. Building allocates and is not real-time safe.
class TextureSet {
 public:
  /// \brief Procedural textures (bricks, tiles, facades with windows, foliage, clouds, ...),
  /// with edges at all scales. Deterministic in \a seed. Thread-safe; the sets of the last
  /// few seeds are cached and shared (they are immutable).
  [[nodiscard]] static std::shared_ptr<const TextureSet> procedural(std::uint64_t seed);

  /// \brief Textures from the photographs (*.png, *.jpg, *.jpeg, any case) in \a dir.
  ///
  /// Each photo is converted to gray, centre-cropped to a square and resized to 256 x 256.
  /// Every material except the sky and the markers gets one of the photos (chosen by \a seed,
  /// spread so that all photos are used); sky and markers stay procedural.
  /// \param[out] error one-line reason on failure (missing or unreadable folder, no images,
  /// an image OpenCV cannot decode or smaller than 16 x 16).
  /// \return nullptr on failure.
  [[nodiscard]] static std::shared_ptr<const TextureSet> fromDirectory(const std::string& dir,
                                                                       std::uint64_t seed,
                                                                       std::string* error);

  /// \brief The texture of \a material.
  [[nodiscard]] const Texture& texture(Material material) const {
    return textures_[static_cast<std::size_t>(material)];
  }

 private:
  std::array<Texture, kMaterialCount> textures_;
};

}  // namespace divsnav::sim
