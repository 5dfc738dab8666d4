#pragma once

#include <cstdint>

#include "divsnav/msg/geometry.h"

namespace divsnav::sim {

/// \brief Surface appearance classes. Each material maps to one texture of a TextureSet
/// and carries a physical texture scale (see materialTexelsPerMetre()).
enum class Material : std::uint8_t {
  kPlaster,       ///< corridor walls
  kDoor,          ///< wooden door panels
  kPoster,        ///< posters and notice boards (high-contrast print)
  kFloorTiles,    ///< indoor floor
  kCeiling,       ///< indoor ceiling panels
  kRoomInterior,  ///< what is seen through an open door
  kFurniture,     ///< cabinets, boxes, bins
  kBrick,         ///< near outdoor walls
  kFacade,        ///< building facades with windows
  kConcrete,      ///< pillars, low walls, bollards
  kCar,           ///< car bodies
  kBark,          ///< tree trunks
  kFoliage,       ///< tree crowns and hedges
  kMetal,         ///< poles, signs
  kPaving,        ///< entrance plaza ground
  kAsphalt,       ///< parking ground
  kPerson,        ///< moving people
  kSky,           ///< sky dome (at infinity)
  kMarkerBlack,   ///< uniform 0 (tests, calibration targets)
  kMarkerWhite,   ///< uniform 255 (tests, calibration targets)
  kCarFront,      ///< car fronts and backs: lights, grille, number plate (one 1.8 m tile)
  kCount,         ///< number of materials (not a material)
};

/// \brief Number of real materials.
inline constexpr int kMaterialCount = static_cast<int>(Material::kCount);

/// \brief Shape of a vertical surface.
enum class SurfaceShape : std::uint8_t {
  kSegment,   ///< a vertical rectangle standing on the segment (x0,y0)-(x1,y1); double-sided
  kCylinder,  ///< a vertical cylinder of radius_m around (x0,y0)
};

/// \brief When a surface exists, depending on Conditions::doors_open.
enum class DoorState : std::uint8_t {
  kAlways,      ///< always present
  kClosedOnly,  ///< present only while doors are closed (the door leaf in its frame)
  kOpenOnly,    ///< present only while doors are open (swung leaf, room behind)
};

/// \brief One vertical textured surface of the world: all geometry the renderer draws
/// besides the floor, the ceiling and the sky.
///
/// A surface spans heights [z_bottom_m, z_top_m]. Texture coordinates are metric: the
/// horizontal one runs along the segment from (x0,y0) (or around the cylinder, arc length)
/// plus texture_u_offset_m, the vertical one runs down from z_top_m plus texture_v_offset_m.
struct Surface {
  SurfaceShape shape = SurfaceShape::kSegment;
  double x0_m = 0.0, y0_m = 0.0;  ///< segment start, or cylinder centre, metres
  double x1_m = 0.0, y1_m = 0.0;  ///< segment end (unused for cylinders), metres
  double radius_m = 0.0;          ///< cylinder radius, metres (unused for segments)
  double z_bottom_m = 0.0;        ///< lower edge above the floor, metres
  double z_top_m = 0.0;           ///< upper edge above the floor, metres
  Material material = Material::kPlaster;
  double texture_u_offset_m = 0.0;  ///< shifts the texture along the surface, metres
  double texture_v_offset_m = 0.0;  ///< shifts the texture vertically, metres
  /// \brief Scales the material's texel density (e.g. 0.5 stretches the texture 2x). > 0.
  double texture_scale = 1.0;
  /// \brief Object this surface belongs to (index into World::objects()), or -1 for fixed
  /// structure (walls, buildings) that landscape changes never touch.
  int object_id = -1;
  DoorState door_state = DoorState::kAlways;
  /// \brief Segments only: drawn only when seen from the right of (x0,y0)->(x1,y1), i.e. the
  /// outside of a closed counter-clockwise outline (box faces); false: seen from both sides.
  bool one_sided = false;
};

/// \brief A movable/removable thing made of one or more surfaces (a car, a tree, a poster).
struct WorldObject {
  double x_m = 0.0, y_m = 0.0;  ///< reference point (for moves and diagnostics), metres
  bool removable = true;        ///< Conditions::removed_objects_fraction may remove or move it
};

}  // namespace divsnav::sim
