#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "divsnav/sim/texture.h"
#include "divsnav/sim/world_types.h"

namespace divsnav::sim {

/// \brief The environments of the paper.
///
/// All presets follow the route (turns included) and extend 25 m (indoor) or 60 m (outdoor)
/// beyond both of its ends; no surface comes within 0.8 m of the route (only the people of
/// Conditions::moving_objects cross it).
/// - corridor: walls 1.0-1.8 m either side, 2.5-3.0 m high, tiled floor, ceiling with light
///   panels, doors (closed leaf or open onto a dark room), posters, cabinets, bins, pillars,
///   brick end walls.
/// - entrance: paved plaza; a building facade 6-10 m to one side with a glass entrance and a
///   canopy; trees, poles, bollards, signs, benches and hedges 1.5-9 m away; a low wall 10-14 m
///   on the other side; buildings 25-70 m away all around; clouds; haze.
/// - parking: asphalt with painted lines; two rows of parked cars each side (first fronts
///   2.8-3.6 m away), light poles, trees, buildings 30-110 m away all around; clouds; haze.
enum class WorldPreset {
  kCorridor,  ///< indoor: walls 1-2 m away, doors, posters, ceiling
  kEntrance,  ///< outdoor: a building entrance, plaza, trees, poles, far buildings
  kParking,   ///< outdoor: rows of cars, light poles, trees, far buildings
};

/// \brief "corridor" / "entrance" / "parking" to a preset; nullopt for anything else.
[[nodiscard]] std::optional<WorldPreset> parseWorldPreset(std::string_view name);
/// \brief The preset's name as parseWorldPreset() accepts it.
[[nodiscard]] std::string_view worldPresetName(WorldPreset preset);

/// \brief What a World is generated from.
struct WorldConfig {
  WorldPreset preset = WorldPreset::kCorridor;
  std::uint64_t seed = 1;   ///< layout and procedural textures
  std::string texture_dir;  ///< empty: procedural textures; else a folder of photographs
  /// \brief Polyline (x, y; theta ignored) the world is laid out around, >= 2 points, metres.
  /// The world follows it, turns included, and extends far beyond both ends.
  std::vector<msg::Pose2> route;
};

/// \brief Floor, ceiling, sky and haze of a world.
struct Environment {
  Material floor = Material::kFloorTiles;
  bool has_ceiling = false;       ///< indoor: a textured ceiling instead of the sky
  double ceiling_height_m = 2.6;  ///< metres above the floor (when has_ceiling)
  double haze_distance_m = 0.0;   ///< > 0: contrast halves every this many metres (outdoor)
  std::uint8_t haze_level = 200;  ///< gray level the haze fades to
};

/// \brief A static 3D world: vertical surfaces (walls, doors, posters, cars, trees, buildings),
/// a floor, a ceiling or a sky, and the textures to draw them with.
///
/// Generated once (allocates, not real-time safe) and then only read; a const World may be
/// shared by several threads and Renderers. Landscape changes, doors and movers are applied by
/// the Renderer from Conditions and never modify the World.
class World {
 public:
  /// \brief Lays out the preset's world around config.route, deterministically from
  /// config.seed (same seed: same world; another seed: another layout).
  /// \param[out] error one-line reason on failure (route with < 2 distinct points, a
  /// non-finite point or longer than 2 km; texture folder missing/empty/unreadable).
  [[nodiscard]] static std::optional<World> generate(const WorldConfig& config, std::string* error);

  /// \brief An empty world (floor and sky/ceiling only) for hand-built scenes and tests.
  [[nodiscard]] static World empty(const Environment& environment,
                                   std::shared_ptr<const TextureSet> textures);

  /// \brief Adds an object made of \a surfaces; returns its id (index into objects()).
  /// The surfaces' object_id is set to the returned id.
  int addObject(const WorldObject& object, std::vector<Surface> surfaces);
  /// \brief Adds fixed structure (object_id -1, never removed or moved).
  void addStructure(const Surface& surface);

  [[nodiscard]] const std::vector<Surface>& surfaces() const { return surfaces_; }
  [[nodiscard]] const std::vector<WorldObject>& objects() const { return objects_; }
  [[nodiscard]] const Environment& environment() const { return environment_; }
  [[nodiscard]] const std::shared_ptr<const TextureSet>& textures() const { return textures_; }
  /// \brief The route the world was laid out around (empty for World::empty()).
  [[nodiscard]] const std::vector<msg::Pose2>& route() const { return route_; }

 private:
  World() = default;

  std::vector<Surface> surfaces_;
  std::vector<WorldObject> objects_;
  Environment environment_;
  std::shared_ptr<const TextureSet> textures_;
  std::vector<msg::Pose2> route_;
};

}  // namespace divsnav::sim
