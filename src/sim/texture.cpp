#include "divsnav/sim/texture.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "world_random.h"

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

double materialTexelsPerMetre(Material material) {
  // One 256-texel tile covers 256 / value metres.
  switch (material) {
    case Material::kPlaster:
      return 128.0;  // 2 m tile
    case Material::kDoor:
      return 256.0 / 0.9;  // one leaf wide
    case Material::kPoster:
      return 256.0 / 0.8;
    case Material::kFloorTiles:
      return 128.0;  // 4 tiles of 0.5 m per 2 m
    case Material::kCeiling:
      return 128.0;
    case Material::kRoomInterior:
      return 64.0;
    case Material::kFurniture:
      return 160.0;
    case Material::kBrick:
      return 128.0;
    case Material::kFacade:
      return 256.0 / 8.0;  // windows every 2 m
    case Material::kConcrete:
      return 128.0;
    case Material::kCar:
      return 256.0 / 4.8;  // one car length
    case Material::kBark:
      return 256.0;
    case Material::kFoliage:
      return 96.0;
    case Material::kMetal:
      return 256.0;
    case Material::kPaving:
      return 128.0;
    case Material::kAsphalt:
      return 96.0;
    case Material::kPerson:
      return 256.0 / 1.7;  // one person height
    case Material::kCarFront:
      return 256.0 / 1.8;  // one car width
    case Material::kSky:
    case Material::kMarkerBlack:
    case Material::kMarkerWhite:
    case Material::kCount:
      return 1.0;
  }
  return 1.0;
}

namespace {

constexpr int kLog2Size = 8;
constexpr int kSize = 1 << kLog2Size;

using detail::hash64;
using detail::Rng;
using detail::unitFromHash;

/// Floating-point canvas the generators paint into, values nominally in [0, 1].
struct Canvas {
  std::vector<float> v = std::vector<float>(kSize * kSize, 0.5f);
  float& at(int x, int y) {
    return v[static_cast<std::size_t>(((y & (kSize - 1)) << kLog2Size) | (x & (kSize - 1)))];
  }
  void fillRect(int x0, int y0, int x1, int y1, float value) {
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        at(x, y) = value;
      }
    }
  }
  void addRect(int x0, int y0, int x1, int y1, float value) {
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        at(x, y) += value;
      }
    }
  }
  void fillCircle(int cx, int cy, int r, float value) {
    for (int y = -r; y <= r; ++y) {
      for (int x = -r; x <= r; ++x) {
        if (x * x + y * y <= r * r) {
          at(cx + x, cy + y) = value;
        }
      }
    }
  }
};

float smooth(float t) {
  return t * t * (3.0f - 2.0f * t);
}

/// Lattice values of (seed, period), cached while one texture is generated (hashing every
/// lattice corner of every texel would dominate the world's generation time).
struct Lattice {
  std::uint64_t seed;
  int period;
  std::vector<float> values;
};
thread_local std::vector<Lattice> t_lattices;

const float* latticeFor(std::uint64_t seed, int period) {
  for (const Lattice& l : t_lattices) {
    if (l.seed == seed && l.period == period) {
      return l.values.data();
    }
  }
  Lattice l{seed, period, std::vector<float>(static_cast<std::size_t>(period) * period)};
  for (int b = 0; b < period; ++b) {
    for (int a = 0; a < period; ++a) {
      l.values[static_cast<std::size_t>(b * period + a)] = static_cast<float>(
          unitFromHash(hash64(seed, static_cast<std::uint64_t>(a), static_cast<std::uint64_t>(b),
                              static_cast<std::uint64_t>(period))));
    }
  }
  t_lattices.push_back(std::move(l));
  return t_lattices.back().values.data();
}

/// Periodic value noise: lattice of period cells across the tile, values in [0, 1].
float valueNoise(std::uint64_t seed, int period, float x, float y) {
  const float fx = x * static_cast<float>(period) / kSize;
  const float fy = y * static_cast<float>(period) / kSize;
  const int ix = static_cast<int>(std::floor(fx));
  const int iy = static_cast<int>(std::floor(fy));
  const float tx = smooth(fx - static_cast<float>(ix));
  const float ty = smooth(fy - static_cast<float>(iy));
  const float* lat = latticeFor(seed, period);
  auto lattice = [&](int a, int b) {
    const int pa = ((a % period) + period) % period;
    const int pb = ((b % period) + period) % period;
    return lat[pb * period + pa];
  };
  const float a = lattice(ix, iy), b = lattice(ix + 1, iy);
  const float c = lattice(ix, iy + 1), d = lattice(ix + 1, iy + 1);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

/// Fractal (fBm) periodic noise in about [0, 1]; base period cells, octaves doubling.
float fbm(std::uint64_t seed, int base_period, int octaves, float x, float y) {
  float sum = 0.0f, amp = 0.5f, norm = 0.0f;
  int period = base_period;
  for (int o = 0; o < octaves && period <= kSize; ++o) {
    sum += amp * valueNoise(seed + static_cast<std::uint64_t>(o), period, x, y);
    norm += amp;
    amp *= 0.55f;
    period *= 2;
  }
  return sum / norm;
}

void addNoise(Canvas& c, std::uint64_t seed, int base_period, int octaves, float amplitude) {
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      c.at(x, y) +=
          amplitude *
          (fbm(seed, base_period, octaves, static_cast<float>(x), static_cast<float>(y)) - 0.5f);
    }
  }
}

void addSpeckle(Canvas& c, Rng& rng, int count, float amplitude) {
  for (int i = 0; i < count; ++i) {
    const int x = rng.integer(0, kSize - 1), y = rng.integer(0, kSize - 1);
    c.at(x, y) += static_cast<float>(rng.uniform(-amplitude, amplitude));
  }
}

Canvas plaster(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.62f);
  addNoise(c, seed, 4, 7, 0.45f);
  addSpeckle(c, rng, 3000, 0.15f);
  // Scuffs and stains.
  for (int i = 0; i < 10; ++i) {
    const int x = rng.integer(0, kSize - 1), y = rng.integer(0, kSize - 1);
    c.addRect(x, y, x + rng.integer(4, 30), y + rng.integer(1, 4),
              static_cast<float>(rng.uniform(-0.25, -0.1)));
  }
  // Panel joint every metre (128 texels) and a skirting-like band near the bottom of a tile.
  for (int x : {0, 128}) {
    c.addRect(x, 0, x + 2, kSize, -0.22f);
  }
  return c;
}

Canvas door(std::uint64_t seed) {
  Canvas c;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const float warp = 12.0f * fbm(seed, 2, 4, static_cast<float>(x), static_cast<float>(y));
      const float grain = 0.5f + 0.5f * std::sin(0.35f * static_cast<float>(x) + warp);
      c.at(x, y) = 0.32f + 0.16f * grain;
    }
  }
  addNoise(c, seed + 11, 16, 4, 0.2f);
  // Panel mouldings and a handle.
  for (int y : {24, 120, 136, 232}) {
    c.addRect(24, y, 232, y + 4, -0.15f);
  }
  for (int x : {24, 228}) {
    c.addRect(x, 24, x + 4, 232, -0.15f);
  }
  c.fillRect(205, 120, 240, 128, 0.85f);
  return c;
}

Canvas poster(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.85f);
  // Picture blocks.
  for (int i = 0; i < 7; ++i) {
    const int x = rng.integer(0, 200), y = rng.integer(0, 140);
    c.fillRect(x, y, x + rng.integer(20, 90), y + rng.integer(20, 90),
               static_cast<float>(rng.uniform(0.05, 0.7)));
  }
  for (int i = 0; i < 5; ++i) {
    c.fillCircle(rng.integer(0, 255), rng.integer(0, 160), rng.integer(6, 28),
                 static_cast<float>(rng.uniform(0.1, 0.9)));
  }
  // Text lines: rows of dark dashes.
  for (int y = 170; y < 250; y += 9) {
    int x = 10;
    while (x < 240) {
      const int w = rng.integer(3, 14);
      c.fillRect(x, y, std::min(x + w, 246), y + 4, 0.1f);
      x += w + rng.integer(2, 5);
    }
  }
  addNoise(c, seed, 8, 5, 0.1f);
  return c;
}

Canvas floorTiles(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  for (int ty = 0; ty < 4; ++ty) {
    for (int tx = 0; tx < 4; ++tx) {
      c.fillRect(tx * 64, ty * 64, tx * 64 + 64, ty * 64 + 64,
                 static_cast<float>(rng.uniform(0.38, 0.62)));
    }
  }
  addNoise(c, seed, 8, 6, 0.35f);
  addSpeckle(c, rng, 6000, 0.3f);
  for (int k = 0; k < 4; ++k) {
    c.fillRect(k * 64, 0, k * 64 + 3, kSize, 0.2f);
    c.fillRect(0, k * 64, kSize, k * 64 + 3, 0.2f);
  }
  return c;
}

Canvas ceiling(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.72f);
  addNoise(c, seed, 16, 5, 0.2f);
  addSpeckle(c, rng, 8000, 0.2f);
  for (int k = 0; k < 2; ++k) {
    c.fillRect(k * 128, 0, k * 128 + 4, kSize, 0.35f);
    c.fillRect(0, k * 128, kSize, k * 128 + 4, 0.35f);
  }
  c.fillRect(40, 40, 88, 216, 0.98f);  // light fitting
  return c;
}

Canvas roomInterior(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.25f);
  addNoise(c, seed, 4, 6, 0.3f);
  for (int i = 0; i < 6; ++i) {
    const int x = rng.integer(0, 220), y = rng.integer(60, 230);
    c.fillRect(x, y, x + rng.integer(15, 60), y + rng.integer(15, 60),
               static_cast<float>(rng.uniform(0.1, 0.5)));
  }
  return c;
}

Canvas furniture(std::uint64_t seed) {
  Canvas c;
  c.fillRect(0, 0, kSize, kSize, 0.5f);
  addNoise(c, seed, 8, 6, 0.3f);
  for (int x : {0, 64, 128, 192}) {
    c.fillRect(x, 0, x + 3, kSize, 0.2f);
    c.fillRect(x + 50, 100, x + 55, 140, 0.85f);  // handles
  }
  c.fillRect(0, 0, kSize, 3, 0.2f);
  return c;
}

Canvas brick(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.75f);  // mortar
  for (int row = 0; row < 16; ++row) {
    const int off = (row % 2) * 16;
    for (int b = -1; b < 8; ++b) {
      const int x = b * 32 + off;
      c.fillRect(x + 2, row * 16 + 2, x + 32, row * 16 + 16,
                 static_cast<float>(rng.uniform(0.28, 0.55)));
    }
  }
  addNoise(c, seed, 16, 5, 0.25f);
  addSpeckle(c, rng, 5000, 0.2f);
  return c;
}

Canvas facade(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.68f);
  addNoise(c, seed, 4, 6, 0.25f);
  // 4 x 4 windows of a 2 m grid; the tile is 8 m.
  for (int wy = 0; wy < 4; ++wy) {
    for (int wx = 0; wx < 4; ++wx) {
      const int x = wx * 64 + 14, y = wy * 64 + 12;
      const float glass = static_cast<float>(rng.uniform(0.08, 0.45));
      c.fillRect(x - 3, y - 3, x + 39, y + 43, 0.9f);  // frame
      c.fillRect(x, y, x + 36, y + 40, glass);
      if (rng.chance(0.4)) {
        c.fillRect(x, y, x + 36, y + rng.integer(5, 30), glass + 0.35f);  // blind
      }
      c.fillRect(x + 17, y, x + 19, y + 40, 0.8f);  // mullion
    }
    c.fillRect(0, wy * 64 + 58, kSize, wy * 64 + 62, 0.45f);  // floor slab line
  }
  return c;
}

Canvas concrete(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.58f);
  addNoise(c, seed, 4, 8, 0.45f);
  addSpeckle(c, rng, 12000, 0.3f);
  for (int i = 0; i < 40; ++i) {
    c.fillCircle(rng.integer(0, 255), rng.integer(0, 255), rng.integer(1, 3), 0.25f);
  }
  c.fillRect(0, 0, kSize, 2, 0.3f);
  return c;
}

Canvas car(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  // One 4.8 m tile (53 texels/m) of a car's side. Rows 0-40: the body (0.75 m) with doors,
  // handles and two wheels 3 m apart; rows 128-157: the cabin (0.55 m) with its windows.
  c.fillRect(0, 0, kSize, kSize, 0.55f);
  c.fillRect(0, 0, kSize, 4, 0.72f);  // shoulder line
  for (int x : {88, 152}) {
    c.fillRect(x, 4, x + 2, 36, 0.3f);          // door gaps
    c.fillRect(x + 10, 11, x + 22, 14, 0.85f);  // handles
  }
  c.fillRect(0, 34, kSize, 40, 0.35f);  // sill
  for (int x : {48, 208}) {
    c.fillCircle(x, 40, 19, 0.08f);  // tyres
    c.fillCircle(x, 40, 8, 0.6f);    // hubs
  }
  c.fillRect(0, 128, kSize, 131, 0.7f);   // roof edge
  c.fillRect(0, 131, kSize, 155, 0.15f);  // windows
  for (int x : {0, 84, 168, 250}) {
    c.fillRect(x, 131, x + 6, 155, 0.5f);  // pillars
  }
  c.fillRect(0, 155, kSize, 157, 0.8f);  // chrome
  addNoise(c, seed, 8, 5, 0.15f);
  addSpeckle(c, rng, 1500, 0.1f);
  return c;
}

Canvas carFront(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  // One 1.8 m tile; a car body (0.75 m) shows its top 107 texel rows: bonnet edge, grille,
  // headlights, bumper with a number plate. The rest of the tile is plain body paint.
  c.fillRect(0, 0, kSize, kSize, 0.55f);
  c.fillRect(0, 0, kSize, 8, 0.7f);    // bonnet edge
  c.fillRect(70, 30, 186, 62, 0.12f);  // grille
  for (int y = 34; y < 60; y += 6) {
    c.fillRect(72, y, 184, y + 2, 0.35f);  // grille slats
  }
  c.fillRect(14, 28, 58, 50, 0.92f);  // headlights
  c.fillRect(198, 28, 242, 50, 0.92f);
  c.fillRect(0, 72, kSize, 96, 0.3f);  // bumper
  c.fillRect(98, 76, 158, 92, 0.9f);   // number plate
  for (int x = 104; x < 152; x += 8) {
    c.fillRect(x, 80, x + 4, 88, 0.15f);  // plate characters
  }
  c.fillRect(0, 96, kSize, 107, 0.1f);  // shadow under the bumper
  addNoise(c, seed, 8, 5, 0.15f);
  addSpeckle(c, rng, 1500, 0.1f);
  return c;
}

Canvas bark(std::uint64_t seed) {
  Canvas c;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      // Stretched vertically: period 32 across, 4 along.
      const float n = fbm(seed, 32, 3, static_cast<float>(x), static_cast<float>(y) * 0.125f);
      c.at(x, y) = 0.15f + 0.55f * n * n;
    }
  }
  addNoise(c, seed + 3, 16, 4, 0.2f);
  return c;
}

Canvas foliage(std::uint64_t seed) {
  Canvas c;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const float n = fbm(seed, 16, 4, static_cast<float>(x), static_cast<float>(y));
      const float fine = valueNoise(seed + 7, 128, static_cast<float>(x), static_cast<float>(y));
      c.at(x, y) = 0.1f + 0.7f * std::clamp((n - 0.35f) * 2.2f, 0.0f, 1.0f) * (0.6f + 0.4f * fine);
    }
  }
  return c;
}

Canvas metal(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  for (int y = 0; y < kSize; ++y) {
    const float row = static_cast<float>(rng.uniform(-0.08, 0.08));
    for (int x = 0; x < kSize; ++x) {
      c.at(x, y) = 0.55f + row;
    }
  }
  addNoise(c, seed, 8, 5, 0.3f);
  for (int y = 0; y < kSize; y += 64) {
    c.fillRect(0, y, kSize, y + 6, 0.3f);  // bands
  }
  return c;
}

Canvas paving(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  for (int ty = 0; ty < 8; ++ty) {
    const int off = (ty % 2) * 16;
    for (int tx = -1; tx < 8; ++tx) {
      c.fillRect(tx * 32 + off + 2, ty * 32 + 2, tx * 32 + off + 32, ty * 32 + 32,
                 static_cast<float>(rng.uniform(0.4, 0.7)));
    }
  }
  for (int k = 0; k < 8; ++k) {
    c.fillRect(0, k * 32, kSize, k * 32 + 2, 0.2f);
  }
  addNoise(c, seed, 8, 6, 0.3f);
  addSpeckle(c, rng, 8000, 0.25f);
  return c;
}

Canvas asphalt(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  c.fillRect(0, 0, kSize, kSize, 0.4f);
  addNoise(c, seed, 4, 8, 0.4f);
  addSpeckle(c, rng, 20000, 0.35f);
  for (int i = 0; i < 6; ++i) {  // patches and cracks
    const int x = rng.integer(0, 255), y = rng.integer(0, 255);
    c.addRect(x, y, x + rng.integer(10, 60), y + rng.integer(10, 60),
              static_cast<float>(rng.uniform(-0.12, 0.12)));
    c.addRect(x, y, x + rng.integer(30, 120), y + 2, -0.2f);
  }
  c.fillRect(0, 120, kSize, 128, 0.9f);  // a painted line every 2.7 m
  return c;
}

Canvas person(std::uint64_t seed) {
  Canvas c;
  Rng rng(seed);
  // 1.7 m = 256 texels: head (0-30), shirt (30-120), trousers (120-240), shoes.
  c.fillRect(0, 0, kSize, 30, 0.7f);
  c.fillRect(0, 0, kSize, 10, 0.15f);  // hair
  c.fillRect(0, 30, kSize, 120, static_cast<float>(rng.uniform(0.3, 0.9)));
  c.fillRect(0, 120, kSize, 240, static_cast<float>(rng.uniform(0.05, 0.35)));
  c.fillRect(0, 240, kSize, kSize, 0.05f);
  for (int x = 0; x < kSize; x += 64) {
    c.fillRect(x, 30, x + 10, 120, 0.2f);  // arms and folds
  }
  addNoise(c, seed, 8, 5, 0.2f);
  return c;
}

/// The sky dome: 512 x 512 (it is seen magnified), clouds with sharp edges and fine detail.
Texture skyTexture(std::uint64_t seed) {
  constexpr int kSkyLog2 = 9, kSky = 1 << kSkyLog2;
  std::vector<std::uint8_t> texels(static_cast<std::size_t>(kSky) * kSky);
  for (int y = 0; y < kSky; ++y) {
    for (int x = 0; x < kSky; ++x) {
      const float fx = 0.5f * static_cast<float>(x), fy = 0.5f * static_cast<float>(y);
      const float n = fbm(seed, 4, 7, fx, fy);
      const float detail = fbm(seed + 99, 64, 3, fx, fy);
      const float cloud = std::clamp((n - 0.42f) * 5.0f, 0.0f, 1.0f);
      const float v = 0.6f + 0.3f * cloud + 0.12f * cloud * (detail - 0.5f);
      texels[static_cast<std::size_t>(y * kSky + x)] =
          static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(v, 0.06f, 0.97f)));
    }
  }
  return *Texture::fromTexels(kSkyLog2, std::move(texels));
}

Canvas uniform(float value) {
  Canvas c;
  c.fillRect(0, 0, kSize, kSize, value);
  return c;
}

Texture toTexture(const Canvas& c, float lo, float hi) {
  t_lattices.clear();
  std::vector<std::uint8_t> texels(c.v.size());
  for (std::size_t i = 0; i < c.v.size(); ++i) {
    const float v = std::clamp(c.v[i], lo, hi);
    texels[i] = static_cast<std::uint8_t>(std::lround(255.0f * v));
  }
  return *Texture::fromTexels(kLog2Size, std::move(texels));
}

Canvas proceduralCanvas(Material m, std::uint64_t seed) {
  const std::uint64_t s = hash64(seed, static_cast<std::uint64_t>(m), 0x7e47);
  switch (m) {
    case Material::kPlaster:
      return plaster(s);
    case Material::kDoor:
      return door(s);
    case Material::kPoster:
      return poster(s);
    case Material::kFloorTiles:
      return floorTiles(s);
    case Material::kCeiling:
      return ceiling(s);
    case Material::kRoomInterior:
      return roomInterior(s);
    case Material::kFurniture:
      return furniture(s);
    case Material::kBrick:
      return brick(s);
    case Material::kFacade:
      return facade(s);
    case Material::kConcrete:
      return concrete(s);
    case Material::kCar:
      return car(s);
    case Material::kBark:
      return bark(s);
    case Material::kFoliage:
      return foliage(s);
    case Material::kMetal:
      return metal(s);
    case Material::kPaving:
      return paving(s);
    case Material::kAsphalt:
      return asphalt(s);
    case Material::kPerson:
      return person(s);
    case Material::kSky:
      break;  // skyTexture()
    case Material::kCarFront:
      return carFront(s);
    case Material::kMarkerBlack:
      return uniform(0.0f);
    case Material::kMarkerWhite:
      return uniform(1.0f);
    case Material::kCount:
      break;
  }
  return uniform(0.5f);
}

bool isMarker(Material m) {
  return m == Material::kMarkerBlack || m == Material::kMarkerWhite;
}

bool hasImageExtension(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

Texture proceduralTexture(Material m, std::uint64_t seed) {
  if (m == Material::kSky) {
    Texture t = skyTexture(hash64(seed, static_cast<std::uint64_t>(m), 0x7e47));
    t_lattices.clear();
    return t;
  }
  // Markers are exact; everything else avoids the extremes so shading never clips.
  const float lo = isMarker(m) ? 0.0f : 0.06f;
  const float hi = isMarker(m) ? 1.0f : 0.97f;
  return toTexture(proceduralCanvas(m, seed), lo, hi);
}

}  // namespace

std::shared_ptr<const TextureSet> TextureSet::procedural(std::uint64_t seed) {
  // The sets are immutable, so the last few are kept and shared: teach and replay worlds, and
  // test suites, generate the same seed many times and the textures are most of the cost.
  static std::mutex mutex;
  static std::deque<std::pair<std::uint64_t, std::shared_ptr<const TextureSet>>> cache;
  constexpr std::size_t kCacheSize = 4;
  {
    const std::lock_guard lock(mutex);
    for (const auto& [s, set] : cache) {
      if (s == seed) {
        return set;
      }
    }
  }
  auto set = std::make_shared<TextureSet>();
  for (int i = 0; i < kMaterialCount; ++i) {
    set->textures_[static_cast<std::size_t>(i)] = proceduralTexture(static_cast<Material>(i), seed);
  }
  const std::lock_guard lock(mutex);
  cache.emplace_back(seed, set);
  if (cache.size() > kCacheSize) {
    cache.pop_front();
  }
  return set;
}

std::shared_ptr<const TextureSet> TextureSet::fromDirectory(const std::string& dir,
                                                            std::uint64_t seed,
                                                            std::string* error) {
  auto fail = [&](const std::string& why) -> std::shared_ptr<const TextureSet> {
    if (error != nullptr) {
      *error = "texture_dir '" + dir + "': " + why;
    }
    return nullptr;
  };
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    return fail(ec ? ec.message() : "does not exist");
  }
  if (!fs::is_directory(dir, ec)) {
    return fail(ec ? ec.message() : "not a directory");
  }
  std::vector<fs::path> files;
  fs::directory_iterator it(dir, ec);
  if (ec) {
    return fail("cannot list: " + ec.message());
  }
  for (const auto& entry : it) {
    std::error_code fec;
    if (entry.is_regular_file(fec) && hasImageExtension(entry.path())) {
      files.push_back(entry.path());
    }
  }
  if (files.empty()) {
    return fail("no .png/.jpg/.jpeg images");
  }
  std::sort(files.begin(), files.end());
  std::vector<Texture> photos;
  for (const fs::path& f : files) {
    cv::Mat gray;
    try {
      gray = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception&) {
      gray.release();
    }
    if (gray.empty()) {
      return fail("cannot decode image " + f.filename().string());
    }
    if (gray.cols < 16 || gray.rows < 16) {
      return fail("image " + f.filename().string() + " is smaller than 16x16");
    }
    const int side = std::min(gray.cols, gray.rows);
    cv::Mat square = gray(cv::Rect((gray.cols - side) / 2, (gray.rows - side) / 2, side, side));
    cv::Mat resized;
    cv::resize(square, resized, cv::Size(kSize, kSize), 0, 0,
               side >= kSize ? cv::INTER_AREA : cv::INTER_LINEAR);
    std::vector<std::uint8_t> texels(static_cast<std::size_t>(kSize) * kSize);
    for (int y = 0; y < kSize; ++y) {
      std::copy_n(resized.ptr<std::uint8_t>(y), kSize, texels.data() + y * kSize);
    }
    photos.push_back(*Texture::fromTexels(kLog2Size, std::move(texels)));
  }
  auto set = std::make_shared<TextureSet>();
  // Materials take the photos in a seeded rotation so every photo is used when there are
  // at least as many materials as photos.
  const auto n = photos.size();
  const std::size_t start = hash64(seed, 0x9407) % n;
  std::size_t k = 0;
  for (int i = 0; i < kMaterialCount; ++i) {
    const auto m = static_cast<Material>(i);
    if (m == Material::kSky || isMarker(m)) {
      set->textures_[static_cast<std::size_t>(i)] = proceduralTexture(m, seed);
    } else {
      set->textures_[static_cast<std::size_t>(i)] = photos[(start + k++) % n];
    }
  }
  return set;
}

}  // namespace divsnav::sim
