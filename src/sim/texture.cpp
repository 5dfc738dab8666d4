#include "divsnav/sim/texture.h"

namespace divsnav::sim {

std::optional<Texture> Texture::fromTexels(int log2_size, std::vector<std::uint8_t> texels) {
  if (log2_size < 0 || log2_size > 12) {
    return std::nullopt;
  }
  const std::size_t n = std::size_t{1} << log2_size;
  if (texels.size() != n * n) {
    return std::nullopt;
  }
  Texture t;
  t.log2_size_ = log2_size;
  std::size_t total = 0;
  for (int l = 0; l <= log2_size; ++l) {
    const std::size_t s = n >> l;
    t.offsets_[static_cast<std::size_t>(l)] = total;
    total += s * s;
  }
  t.data_.resize(total);
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < n * n; ++i) {
    t.data_[i] = texels[i];
    sum += texels[i];
  }
  t.mean_ = static_cast<std::uint8_t>(sum / (n * n));
  for (int l = 1; l <= log2_size; ++l) {
    const std::size_t s = n >> l;
    const std::uint8_t* src = t.data_.data() + t.offsets_[static_cast<std::size_t>(l - 1)];
    std::uint8_t* dst = t.data_.data() + t.offsets_[static_cast<std::size_t>(l)];
    for (std::size_t y = 0; y < s; ++y) {
      for (std::size_t x = 0; x < s; ++x) {
        const std::size_t a = (2 * y) * (2 * s) + 2 * x;
        const unsigned v = src[a] + src[a + 1] + src[a + 2 * s] + src[a + 2 * s + 1];
        dst[y * s + x] = static_cast<std::uint8_t>((v + 2) / 4);
      }
    }
  }
  return t;
}

double materialTexelsPerMetre(Material) {
  return 128.0;
}

std::shared_ptr<const TextureSet> TextureSet::procedural(std::uint64_t) {
  auto set = std::make_shared<TextureSet>();
  for (auto& t : set->textures_) {
    t = *Texture::fromTexels(1, std::vector<std::uint8_t>(4, 128));
  }
  return set;
}

std::shared_ptr<const TextureSet> TextureSet::fromDirectory(const std::string& dir, std::uint64_t,
                                                            std::string* error) {
  if (error != nullptr) {
    *error = "texture_dir '" + dir + "': not implemented yet";
  }
  return nullptr;
}

}  // namespace divsnav::sim
