#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "divsnav/sim/world.h"
#include "test_world_helpers.h"

namespace divsnav::sim {
namespace {

using testing::straightRoute;
using testing::TempDir;

bool sameSurface(const Surface& a, const Surface& b) {
  return a.shape == b.shape && a.x0_m == b.x0_m && a.y0_m == b.y0_m && a.x1_m == b.x1_m &&
         a.y1_m == b.y1_m && a.radius_m == b.radius_m && a.z_bottom_m == b.z_bottom_m &&
         a.z_top_m == b.z_top_m && a.material == b.material &&
         a.texture_u_offset_m == b.texture_u_offset_m && a.object_id == b.object_id &&
         a.door_state == b.door_state;
}

/// Distance from (x, y) to a surface's footprint (segment or circle), metres.
double distanceTo(const Surface& s, double x, double y) {
  if (s.shape == SurfaceShape::kCylinder) {
    return std::max(0.0, std::hypot(x - s.x0_m, y - s.y0_m) - s.radius_m);
  }
  const double dx = s.x1_m - s.x0_m, dy = s.y1_m - s.y0_m;
  const double len2 = dx * dx + dy * dy;
  const double t =
      len2 > 0 ? std::clamp(((x - s.x0_m) * dx + (y - s.y0_m) * dy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(x - (s.x0_m + t * dx), y - (s.y0_m + t * dy));
}

int countMaterial(const World& w, Material m) {
  return static_cast<int>(std::count_if(w.surfaces().begin(), w.surfaces().end(),
                                        [m](const Surface& s) { return s.material == m; }));
}

TEST(WorldPreset, NamesRoundTrip) {
  for (auto p : {WorldPreset::kCorridor, WorldPreset::kEntrance, WorldPreset::kParking}) {
    EXPECT_EQ(parseWorldPreset(worldPresetName(p)), p);
  }
  EXPECT_EQ(parseWorldPreset("Corridor"), std::nullopt);
  EXPECT_EQ(parseWorldPreset("garage"), std::nullopt);
}

TEST(World, RejectsRoutesWithoutTwoDistinctPoints) {
  std::string error;
  WorldConfig c;
  // GIVEN an empty route, a single point, two equal points, a NaN THEN clear errors
  EXPECT_FALSE(World::generate(c, &error).has_value());
  EXPECT_NE(error.find("route"), std::string::npos);
  c.route = {{1, 1, 0}};
  EXPECT_FALSE(World::generate(c, &error).has_value());
  c.route = {{1, 1, 0}, {1, 1, 0}};
  EXPECT_FALSE(World::generate(c, &error).has_value());
  c.route = {{0, 0, 0}, {std::nan(""), 1, 0}};
  error.clear();
  EXPECT_FALSE(World::generate(c, &error).has_value());
  EXPECT_NE(error.find("non-finite"), std::string::npos);
  // GIVEN a route far longer than any experiment THEN an error, not minutes of generation
  c.route = {{0, 0, 0}, {1e6, 0, 0}};
  error.clear();
  EXPECT_FALSE(World::generate(c, &error).has_value());
  EXPECT_NE(error.find("at most 2000 m"), std::string::npos) << error;
}

TEST(World, SameSeedGivesTheSameWorldAndAnotherSeedAnotherOne) {
  for (auto preset : {WorldPreset::kCorridor, WorldPreset::kEntrance, WorldPreset::kParking}) {
    SCOPED_TRACE(std::string(worldPresetName(preset)));
    std::string error;
    // GIVEN two worlds from seed 7 and one from seed 8
    const auto a = World::generate(straightRoute(preset, 7), &error);
    const auto b = World::generate(straightRoute(preset, 7), &error);
    const auto c = World::generate(straightRoute(preset, 8), &error);
    ASSERT_TRUE(a && b && c) << error;
    // THEN the two seed-7 worlds are surface-for-surface identical
    ASSERT_EQ(a->surfaces().size(), b->surfaces().size());
    for (std::size_t i = 0; i < a->surfaces().size(); ++i) {
      ASSERT_TRUE(sameSurface(a->surfaces()[i], b->surfaces()[i])) << i;
    }
    // AND the seed-8 world is laid out differently
    bool differs = a->surfaces().size() != c->surfaces().size();
    for (std::size_t i = 0; !differs && i < a->surfaces().size(); ++i) {
      differs = !sameSurface(a->surfaces()[i], c->surfaces()[i]);
    }
    EXPECT_TRUE(differs);
  }
}

TEST(World, CorridorWallsFollowTheRouteThroughATurnAndBeyondItsEnds) {
  // GIVEN an L-shaped route: 10 m along +x, then a 90 deg left turn, 10 m along +y
  WorldConfig c = straightRoute(WorldPreset::kCorridor, 3);
  c.route = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}};
  std::string error;
  const auto w = World::generate(c, &error);
  ASSERT_TRUE(w) << error;
  // THEN everywhere along the route (and 20 m beyond both ends) a wall stands 0.9-2.0 m away on
  // the left and on the right
  std::vector<std::array<double, 4>> probes;  // x, y, left normal x, y
  for (double s = -20.0; s <= 30.0; s += 0.5) {
    if (s <= 10.0) {
      probes.push_back({s, 0.0, 0.0, 1.0});
    } else {
      probes.push_back({10.0, s - 10.0, -1.0, 0.0});
    }
  }
  for (const auto& p : probes) {
    if (std::abs(p[0] - 10.0) < 2.5 && std::abs(p[1]) < 2.5) {
      continue;  // the corner itself
    }
    for (double side : {1.0, -1.0}) {
      // The nearest plaster/door surface along the side direction.
      double best = 1e9;
      for (const Surface& s : w->surfaces()) {
        if (s.material != Material::kPlaster && s.material != Material::kDoor) {
          continue;
        }
        if (s.door_state == DoorState::kOpenOnly) {
          continue;
        }
        for (double d = 0.5; d <= 2.5; d += 0.05) {
          if (distanceTo(s, p[0] + side * d * p[2], p[1] + side * d * p[3]) < 0.03) {
            best = std::min(best, d);
            break;
          }
        }
      }
      EXPECT_GE(best, 0.9) << p[0] << "," << p[1] << " side " << side;
      EXPECT_LE(best, 2.0) << p[0] << "," << p[1] << " side " << side;
    }
  }
  // AND it has doors (both states) and posters
  EXPECT_GT(countMaterial(*w, Material::kDoor), 2);
  EXPECT_GT(countMaterial(*w, Material::kPoster), 2);
  EXPECT_TRUE(std::any_of(w->surfaces().begin(), w->surfaces().end(),
                          [](const Surface& s) { return s.door_state == DoorState::kOpenOnly; }));
}

TEST(World, EveryCorridorSeedHasDoorsAndPostersAlongTheRoute) {
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::string error;
    const auto w = World::generate(straightRoute(WorldPreset::kCorridor, seed), &error);
    ASSERT_TRUE(w) << error;
    // THEN within the 10 m route and 15 m ahead of it there are closed doors and posters
    int doors = 0, posters = 0;
    for (const Surface& s : w->surfaces()) {
      const bool near = s.x0_m > -2.0 && s.x0_m < 25.0;
      doors += near && s.material == Material::kDoor && s.door_state == DoorState::kClosedOnly;
      posters += near && s.material == Material::kPoster;
    }
    EXPECT_GE(doors, 2);
    EXPECT_GE(posters, 2);
  }
}

TEST(World, DenseRoutePolylinesGiveTheSameKindOfWorld) {
  // GIVEN a 10 m straight route given as a point every 5 cm (as divs-sim samples routes)
  WorldConfig dense = straightRoute(WorldPreset::kCorridor, 4);
  dense.route.clear();
  for (int i = 0; i <= 200; ++i) {
    dense.route.push_back({0.05 * i, 0.0, 0.0});
  }
  std::string error;
  const auto w = World::generate(dense, &error);
  const auto sparse = World::generate(straightRoute(WorldPreset::kCorridor, 4), &error);
  ASSERT_TRUE(w && sparse) << error;
  // THEN the corridor has doors and posters along long walls, exactly as from the two-point
  // route, and keeps the dense route for the movers
  EXPECT_EQ(w->surfaces().size(), sparse->surfaces().size());
  EXPECT_GT(countMaterial(*w, Material::kDoor), 2);
  EXPECT_GT(countMaterial(*w, Material::kPoster), 2);
  EXPECT_EQ(w->route().size(), 201u);
}

TEST(World, OutdoorPresetsHaveFarBuildingsAndTheirOwnFurniture) {
  for (auto preset : {WorldPreset::kEntrance, WorldPreset::kParking}) {
    SCOPED_TRACE(std::string(worldPresetName(preset)));
    std::string error;
    const auto w = World::generate(straightRoute(preset, 5), &error);
    ASSERT_TRUE(w) << error;
    EXPECT_FALSE(w->environment().has_ceiling);
    // THEN buildings stand tens of metres away, also well beyond the route's end
    double farthest_lateral = 0.0, farthest_ahead = 0.0;
    for (const Surface& s : w->surfaces()) {
      if (s.material == Material::kFacade) {
        farthest_lateral = std::max(farthest_lateral, std::abs(s.y0_m));
        farthest_ahead = std::max(farthest_ahead, s.x0_m);
      }
    }
    EXPECT_GT(farthest_lateral, 30.0);
    EXPECT_GT(farthest_ahead, 60.0);
    // AND poles or trees near the route, cars in the parking
    EXPECT_GT(countMaterial(*w, Material::kMetal) + countMaterial(*w, Material::kBark), 3);
    if (preset == WorldPreset::kParking) {
      EXPECT_GT(countMaterial(*w, Material::kCar), 40);
    }
  }
}

TEST(World, NothingStandsOnARouteWithTurns) {
  // GIVEN a route with a left and a right turn (where one leg's roadside is the next one's lane),
  // or a sampled arc
  std::vector<std::array<double, 2>> route_points;
  for (auto preset : {WorldPreset::kCorridor, WorldPreset::kEntrance, WorldPreset::kParking}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      SCOPED_TRACE(std::string(worldPresetName(preset)) + " seed " + std::to_string(seed));
      WorldConfig c = straightRoute(preset, seed);
      c.route = {{0, 0, 0}, {8, 0, 0}, {8, 8, 0}, {16, 8, 0}};
      route_points.clear();
      for (double s = 0.0; s <= 24.0; s += 0.2) {
        route_points.push_back(s <= 8    ? std::array{s, 0.0}
                               : s <= 16 ? std::array{8.0, s - 8.0}
                                         : std::array{s - 8.0, 8.0});
      }
      if (seed == 3) {
        // A 90 deg left arc of radius 2 m sampled every 5 cm, then 6 m straight.
        c.route.clear();
        route_points.clear();
        for (int i = 0; i <= 62; ++i) {
          const double a = 0.5 * std::numbers::pi * i / 62.0;
          c.route.push_back({2.0 * std::sin(a), 2.0 - 2.0 * std::cos(a), 0.0});
          route_points.push_back({c.route.back().x_m, c.route.back().y_m});
        }
        for (double y = 2.0; y <= 8.0; y += 0.2) {
          route_points.push_back({2.0, y});
        }
        c.route.push_back({2.0, 8.0, 0.0});
      }
      std::string error;
      const auto w = World::generate(c, &error);
      ASSERT_TRUE(w) << error;
      // THEN no surface (closed doors included) comes within 0.8 m of the route
      for (const Surface& surf : w->surfaces()) {
        if (surf.door_state == DoorState::kOpenOnly) {
          continue;  // swung leaves stand in the wall's recess, checked with the doors closed
        }
        for (const auto& p : route_points) {
          ASSERT_GT(distanceTo(surf, p[0], p[1]), 0.8)
              << "material " << static_cast<int>(surf.material) << " at " << p[0] << "," << p[1];
        }
      }
    }
  }
}

TEST(Texture, MipLevelsAreBoxAverages) {
  // GIVEN a 2 x 2 texture 0, 100, 200, 40
  const auto t = Texture::fromTexels(1, {0, 100, 200, 40});
  ASSERT_TRUE(t);
  EXPECT_EQ(t->levels(), 2);
  EXPECT_EQ(t->texel(0, 1, 1), 40);
  EXPECT_EQ(t->texel(0, 3, 2), 100);  // wraps: (3, 2) -> (1, 0)
  EXPECT_EQ(t->texel(1, 0, 0), 85);   // (0 + 100 + 200 + 40) / 4
  EXPECT_FALSE(Texture::fromTexels(2, {1, 2, 3}).has_value());
  EXPECT_FALSE(Texture::fromTexels(13, {}).has_value());
}

TEST(Texture, ProceduralTexturesAreDeterministicAndSeeded) {
  // GIVEN the set of seed 100, then enough other seeds to push it out of the cache
  const auto first = TextureSet::procedural(100);
  for (std::uint64_t s = 101; s < 110; ++s) {
    (void)TextureSet::procedural(s);
  }
  const auto again = TextureSet::procedural(100);
  const auto other = TextureSet::procedural(101);
  ASSERT_NE(first.get(), again.get()) << "expected a regenerated set";
  // THEN regenerating gives the same texels, another seed different ones
  for (int m = 0; m < kMaterialCount; ++m) {
    const Texture& a = first->texture(static_cast<Material>(m));
    const Texture& b = again->texture(static_cast<Material>(m));
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(std::equal(a.levelData(0), a.levelData(0) + a.size() * a.size(), b.levelData(0)))
        << "material " << m;
  }
  const Texture& a = first->texture(Material::kBrick);
  const Texture& c = other->texture(Material::kBrick);
  EXPECT_FALSE(std::equal(a.levelData(0), a.levelData(0) + a.size() * a.size(), c.levelData(0)));
}

TEST(TextureDir, PhotographsBecomeTheSurfaceTextures) {
  // GIVEN a folder of three flat "photographs" at levels 40, 120, 200 (png and jpg)
  TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  ASSERT_TRUE(cv::imwrite(dir.path() + "/a.png", cv::Mat(64, 96, CV_8UC3, cv::Scalar(40, 40, 40))));
  ASSERT_TRUE(cv::imwrite(dir.path() + "/b.PNG", cv::Mat(80, 80, CV_8U, cv::Scalar(120))));
  ASSERT_TRUE(cv::imwrite(dir.path() + "/c.jpg", cv::Mat(300, 200, CV_8U, cv::Scalar(200))));
  std::ofstream(dir.path() + "/notes.txt") << "not an image";
  WorldConfig c = straightRoute(WorldPreset::kCorridor, 1);
  c.texture_dir = dir.path();
  std::string error;
  const auto w = World::generate(c, &error);
  ASSERT_TRUE(w) << error;
  // THEN every surface material uses one of the photos, all photos are used, and the sky stays
  // procedural
  std::set<int> seen;
  for (Material m : {Material::kPlaster, Material::kDoor, Material::kPoster, Material::kFloorTiles,
                     Material::kCeiling, Material::kCar}) {
    const int mean = w->textures()->texture(m).mean();
    EXPECT_TRUE(std::abs(mean - 40) <= 2 || std::abs(mean - 120) <= 2 || std::abs(mean - 200) <= 2)
        << mean;
    seen.insert((mean + 40) / 80);
  }
  EXPECT_EQ(seen.size(), 3u);
  const auto procedural = World::generate(straightRoute(WorldPreset::kCorridor, 1), &error);
  ASSERT_TRUE(procedural);
  EXPECT_EQ(w->textures()->texture(Material::kSky).mean(),
            procedural->textures()->texture(Material::kSky).mean());
}

TEST(TextureDir, MissingEmptyOrUnreadableFoldersAreClearErrors) {
  WorldConfig c = straightRoute(WorldPreset::kEntrance, 1);
  std::string error;
  // GIVEN a folder that does not exist
  c.texture_dir = "/nonexistent/divsnav/textures";
  EXPECT_FALSE(World::generate(c, &error).has_value());
  EXPECT_NE(error.find("/nonexistent/divsnav/textures"), std::string::npos);
  // GIVEN an empty folder
  TempDir empty;
  c.texture_dir = empty.path();
  error.clear();
  EXPECT_FALSE(World::generate(c, &error).has_value());
  EXPECT_NE(error.find("no .png"), std::string::npos) << error;
  // GIVEN a folder whose only "png" is garbage
  TempDir bad;
  std::ofstream(bad.path() + "/broken.png") << "definitely not a png";
  c.texture_dir = bad.path();
  error.clear();
  EXPECT_FALSE(World::generate(c, &error).has_value());
  EXPECT_NE(error.find("broken.png"), std::string::npos) << error;
  // GIVEN a file instead of a folder
  c.texture_dir = bad.path() + "/broken.png";
  error.clear();
  EXPECT_FALSE(World::generate(c, &error).has_value());
  EXPECT_NE(error.find("not a directory"), std::string::npos) << error;
}

}  // namespace
}  // namespace divsnav::sim
