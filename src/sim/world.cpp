#include "divsnav/sim/world.h"

#include <cmath>

namespace divsnav::sim {

std::optional<WorldPreset> parseWorldPreset(std::string_view name) {
  if (name == "corridor")
    return WorldPreset::kCorridor;
  if (name == "entrance")
    return WorldPreset::kEntrance;
  if (name == "parking")
    return WorldPreset::kParking;
  return std::nullopt;
}

std::string_view worldPresetName(WorldPreset preset) {
  switch (preset) {
    case WorldPreset::kCorridor:
      return "corridor";
    case WorldPreset::kEntrance:
      return "entrance";
    case WorldPreset::kParking:
      return "parking";
  }
  return "corridor";
}

World World::empty(const Environment& environment, std::shared_ptr<const TextureSet> textures) {
  World w;
  w.environment_ = environment;
  w.textures_ = std::move(textures);
  return w;
}

int World::addObject(const WorldObject& object, std::vector<Surface> surfaces) {
  const int id = static_cast<int>(objects_.size());
  objects_.push_back(object);
  for (Surface& s : surfaces) {
    s.object_id = id;
    surfaces_.push_back(s);
  }
  return id;
}

void World::addStructure(const Surface& surface) {
  surfaces_.push_back(surface);
  surfaces_.back().object_id = -1;
}

std::optional<World> World::generate(const WorldConfig& config, std::string* error) {
  if (config.route.size() < 2) {
    if (error != nullptr)
      *error = "world route needs at least 2 points";
    return std::nullopt;
  }
  World w = empty(Environment{}, TextureSet::procedural(config.seed));
  w.route_ = config.route;
  return w;
}

}  // namespace divsnav::sim
