#include "divsnav/sim/renderer.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "world_random.h"

namespace divsnav::sim {

namespace {

constexpr double kNear_m = 0.02;             // surfaces closer than this are not drawn
constexpr double kMaxPlaneDepth_m = 5000.0;  // floor/ceiling beyond this are flat mean
constexpr int kMaxHitsPerColumn = 48;
constexpr double kAmbient = 0.6;                // share of light that does not depend on direction
constexpr int kShadowFactor = 165;              // floor under a shadow keeps 165/256 of its light
constexpr double kShadowLengthPerHeight = 1.0;  // outdoor wall shadows: sun 45 degrees up
constexpr double kShadowRange_m = 120.0;        // shadows farther ahead are not drawn
constexpr double kExposureSlot_s = 0.5;         // auto-exposure may jump at most once per slot
constexpr double kExposureJumpChance = 0.25;
constexpr int kExposureLookBack = 24;  // slots searched back for the last jump
constexpr std::size_t kNoiseTableSize = 4096;
constexpr double kPersonRadius_m = 0.25;
constexpr double kPersonHeight_m = 1.7;
constexpr double kSkyTexelsPerUnit = 128.0;  // cloud layer: one 512-texel tile per 4 units
constexpr double kSkyHazeUnits = 3.0;        // clouds fade to haze towards the horizon
constexpr double kSkyDarkening = 0.3;        // the sky is darker high up
// A pitched camera casts its vertical surfaces in a level canvas at most this many times the
// image's width (steeper views get coarser canvas columns instead of a wider canvas).
constexpr int kMaxCanvasWidthFactor = 4;

/// A surface ready for casting: geometry in world coordinates plus draw constants.
struct CastSurface {
  SurfaceShape shape = SurfaceShape::kSegment;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0, r = 0;
  double z0 = 0, z1 = 0;
  double length = 0;                    // segment length, metres
  double nx = 0, ny = 0;                // unit normal (left of x0->x1)
  double shade_pos = 1, shade_neg = 1;  // shading seen from the +normal / -normal side
  double u_off = 0, v_off = 0;
  double texels_per_m = 1;
  const Texture* texture = nullptr;
  bool one_sided = false;
};

struct Hit {
  float depth;  // along the optical axis, metres
  double u_m;   // texture coordinate along the surface, metres
  float shade;  // [0, 1]
  const CastSurface* surface;
};

struct ShadowDisc {
  double x = 0, y = 0, r = 0;
};

/// Floor shadow of a wall outdoors: the wall's foot and its foot moved away from the light by
/// its height (sun 45 degrees up). Counter-clockwise.
struct ShadowQuad {
  std::array<double, 4> x{}, y{};
};

struct Mover {
  double cx = 0, cy = 0;  // crossing point
  double nx = 0, ny = 0;  // crossing direction (unit)
  double half_span = 0;   // walks from -half_span to +half_span, metres
  double speed = 0;       // m/s
  double phase = 0;       // [0, 1)
  double u_off = 0;
};

double shadeFor(double nx, double ny, double lx, double ly) {
  return kAmbient + (1.0 - kAmbient) * std::max(0.0, nx * lx + ny * ly);
}

/// One frame's camera pose and how many of the shadow casters it sees (the first nshadow of
/// State::frame_shadows, the first nquad of State::frame_quads).
struct FrameView {
  msg::Pose2 cam;        // camera pose, world frame
  double c = 1, sn = 0;  // cos and sin of cam.theta_rad
  std::size_t nshadow = 0;
  std::size_t nquad = 0;

  /// World point (x, y) in the camera's level frame: metres forward and to the left.
  void toCam(double x, double y, double& fwd, double& left) const {
    const double dx = x - cam.x_m, dy = y - cam.y_m;
    fwd = dx * c + dy * sn;
    left = -dx * sn + dy * c;
  }
};

/// Bounding box of one object's surfaces (after its move), metres; empty when x1 < x0.
struct Extent {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, zmin = 1e300, zmax = -1e300;
};

/// The landscape changes of one configuration, per object of the World.
struct LandscapeChanges {
  std::vector<int> fate;                     // 0 keep, 1 removed, 2 moved
  std::vector<std::array<double, 2>> moves;  // x, y offset of a moved object, metres
};

/// A hit's texture as painting needs it: mip level data and the fixed-point texture column,
/// blended as (texel * ga + gb) >> 8.
struct HitTexels {
  int level = 0;
  double tpm_l = 1;  // texels per metre at this level
  int l2 = 0;
  std::uint32_t mask = 0;
  const std::uint8_t* data = nullptr;
  std::uint32_t ufix = 0;  // texture column, 16.16 fixed point
  std::uint32_t tu = 0;    // its texel
  int ga = 0, gb = 0;
};

}  // namespace

struct Renderer::State {
  CameraModel camera;
  Conditions conditions;
  Environment env;
  std::shared_ptr<const TextureSet> textures;
  double light_x = 1, light_y = 0;

  std::vector<CastSurface> surfaces;         // static, after removals/moves/doors
  std::vector<ShadowDisc> shadows;           // static objects
  std::vector<ShadowQuad> quads;             // static walls (outdoor)
  std::vector<std::uint32_t> frame_quads;    // per frame: indices of the visible quads
  std::vector<double> quad_fmin, quad_fmax;  // per frame: their forward extent, metres
  std::vector<std::uint8_t> row_mask;        // per floor row: 1 where shadowed
  std::vector<Mover> movers;
  std::vector<CastSurface> mover_surfaces;  // per frame
  std::vector<ShadowDisc> frame_shadows;    // per frame: visible discs (camera frame)
  std::vector<double> shadow_fwd;           // per frame: forward coordinate of each disc

  // Camera constants.
  double f = 1, cx = 0, cy = 0, h = 0.5;
  double cos_pitch = 1, sin_pitch = 0;
  bool pitched = false;
  std::vector<double> col_k;  // (cx - (i + 0.5)) / f

  // Vertical surfaces are cast per column of a level camera: the image itself when the camera
  // is level; else a canvas with one row per image row (row j holds what the level directions
  // of image row j see, which all share one down-per-forward slope) and canvas columns spaced
  // by azimuth tangent 1 / canvas_f, then looked up per image pixel.
  int canvas_w = 0;
  double canvas_f = 1, canvas_cx = 0;
  std::vector<double> canvas_k;       // per canvas column: (canvas_cx - (c + 0.5)) / canvas_f
  std::vector<double> row_slope;      // per row: down per forward metre of its rays (±inf)
  std::vector<double> row_forward;    // per row: forward component of its unit-z ray
  std::vector<std::uint8_t> canvas;   // canvas_w * height, pitched only
  std::vector<std::uint8_t> covered;  // canvas_w * height: 1 where a surface was painted

  // Per frame scratch.
  std::vector<Hit> hits;       // canvas_w * kMaxHitsPerColumn
  std::vector<int> hit_count;  // per canvas column

  std::array<std::int16_t, kNoiseTableSize> noise{};
  std::array<std::uint8_t, 256> lut{};
  double lut_exposure = -1.0;

  // configure()'s steps, in this order after camera, conditions, env, textures and the light
  // are set. They allocate (not real-time safe).

  /// Casts the World's surfaces after removals, moves and door states into surfaces, and the
  /// floor discs of the objects standing on the floor into shadows.
  void buildSurfaces(const World& world);
  /// Outdoors: the floor shadows of the walls standing on the ground into quads; sizes the
  /// per-frame quad arrays and row_mask.
  void buildWallShadows(const World& world);
  /// Seeds conditions.moving_objects people crossing the World's route into movers; sizes the
  /// per-frame mover and shadow arrays (after buildSurfaces()).
  void seedMovers(const World& world);
  /// The camera's constants, per-row ray slopes and the canvas; sizes the hit buffers.
  void setUpCamera();
  /// Fills the noise table from conditions.noise_sigma and conditions.seed.
  void seedNoise();

  // render()'s phases, in this order; real-time safe: no allocation, lock or I/O.

  /// The camera pose of \a robot; moves the movers to \a time_s and lists the shadow casters
  /// in front of the camera.
  FrameView placeFrame(const msg::Pose2& robot, double time_s);
  /// 1. Every row of \a out: floor (with shadows), ceiling, sky or haze.
  void drawPlanes(const FrameView& v, std::span<std::uint8_t> out);
  /// 2. Collects each canvas column's nearest kMaxHitsPerColumn surface hits.
  void castSurfaces(const FrameView& v);
  /// 3. Paints every column's hits far to near into \a out (level) or the canvas (pitched).
  void paintColumns(std::span<std::uint8_t> out);
  /// 3b. Pitched only: copies the painted canvas pixels into \a out.
  void resampleCanvas(std::span<std::uint8_t> out) const;
  /// 4. Exposure at \a time_s, gain and gamma through the table, then sensor noise.
  void applySensor(double time_s, std::span<std::uint8_t> out);

  // Helpers of the phases.

  /// Moves each mover to where it walks at \a time_s: fills mover_surfaces.
  void placeMovers(double time_s);
  /// Lists the shadow discs and quads the camera may see the floor of (fills v's counts).
  void collectShadows(FrameView& v);
  /// Draws one row of a horizontal plane \a z_m above or below the camera seen from (ox, oy)
  /// at ray scale \a t; \return the row's first floor point and per-column step (x, y, dx, dy).
  std::array<double, 4> drawPlaneRow(std::uint8_t* row, const FrameView& v, double ox, double oy,
                                     double t, double forward, const Texture& tex, double tpm,
                                     double z_m, double keep, double gain) const;
  /// Darkens the pixels of a floor \a row at forward distance \a depth that lie in a shadow.
  void shadeFloorRow(std::uint8_t* row, const FrameView& v, const std::array<double, 4>& line,
                     double depth);
  /// Keeps a hit of canvas column \a col, replacing the farthest when the column is full.
  void addHit(int col, double depth, double u_m, double shade, const CastSurface* surf);
  /// Adds the hits of a segment to the canvas columns it spans.
  void castSegment(const CastSurface& cs, const FrameView& v);
  /// Adds the hits of a cylinder to the canvas columns it spans.
  void castCylinder(const CastSurface& cs, const FrameView& v);
  /// The rows [j0, j1) that \a hit covers in its column; \return false when none.
  bool hitRows(const Hit& hit, int& j0, int& j1) const;
  /// The mip level, texture column and shade/haze blend of \a hit.
  HitTexels hitTexels(const Hit& hit) const;
  /// Paints \a hit into rows [j0, j1) of canvas column \a col and marks them covered.
  void paintOnCanvas(const Hit& hit, const HitTexels& tx, int col, int j0, int j1);
  /// Paints \a hit into rows [j0, j1) of image column \a col of \a out (a level camera).
  void paintInImage(const Hit& hit, const HitTexels& tx, int col, int j0, int j1,
                    std::uint8_t* out) const;
};

Renderer::Renderer() = default;
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

namespace {

CastSurface makeCast(const Surface& s, const TextureSet& tex, double lx, double ly, double dx,
                     double dy) {
  CastSurface c;
  c.shape = s.shape;
  c.x0 = s.x0_m + dx;
  c.y0 = s.y0_m + dy;
  c.x1 = s.x1_m + dx;
  c.y1 = s.y1_m + dy;
  c.r = s.radius_m;
  c.z0 = s.z_bottom_m;
  c.z1 = s.z_top_m;
  c.u_off = s.texture_u_offset_m;
  c.v_off = s.texture_v_offset_m;
  c.texels_per_m = materialTexelsPerMetre(s.material) * (s.texture_scale > 0 ? s.texture_scale : 1);
  c.texture = &tex.texture(s.material);
  c.one_sided = s.one_sided;
  if (s.shape == SurfaceShape::kSegment) {
    c.length = std::hypot(c.x1 - c.x0, c.y1 - c.y0);
    if (c.length > 0) {
      c.nx = -(c.y1 - c.y0) / c.length;
      c.ny = (c.x1 - c.x0) / c.length;
    }
    c.shade_pos = shadeFor(c.nx, c.ny, lx, ly);
    c.shade_neg = shadeFor(-c.nx, -c.ny, lx, ly);
  }
  return c;
}

}  // namespace

namespace {

/// Which removable objects \a conditions removes or moves, and by how much (seeded per object).
LandscapeChanges decideLandscapeChanges(const std::vector<WorldObject>& objects,
                                        const Conditions& conditions) {
  LandscapeChanges ch;
  ch.fate.assign(objects.size(), 0);
  ch.moves.assign(objects.size(), {0.0, 0.0});
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (!objects[i].removable) {
      continue;
    }
    const std::uint64_t hsh = detail::hash64(conditions.seed, i, 0x4e30);
    if (detail::unitFromHash(hsh) < conditions.removed_objects_fraction) {
      detail::Rng rng(hsh);
      if (rng.chance(0.5)) {
        ch.fate[i] = 1;
      } else {
        ch.fate[i] = 2;
        const double a = rng.uniform(0, 2 * std::numbers::pi), d = rng.uniform(0.4, 1.0);
        ch.moves[i] = {d * std::cos(a), d * std::sin(a)};
      }
    }
  }
  return ch;
}

/// True when \a surf exists with the doors as \a doors_open says and has a height.
bool drawnWithDoors(const Surface& surf, bool doors_open) {
  if (surf.door_state == DoorState::kClosedOnly && doors_open) {
    return false;
  }
  if (surf.door_state == DoorState::kOpenOnly && !doors_open) {
    return false;
  }
  return surf.z_top_m > surf.z_bottom_m;
}

}  // namespace

void Renderer::State::buildSurfaces(const World& world) {
  // Landscape changes: each removable object is removed or moved with the given probability.
  const auto& objects = world.objects();
  const LandscapeChanges changes = decideLandscapeChanges(objects, conditions);
  std::vector<Extent> extents(objects.size());
  for (const Surface& surf : world.surfaces()) {
    if (!drawnWithDoors(surf, conditions.doors_open)) {
      continue;
    }
    double dx = 0, dy = 0;
    if (surf.object_id >= 0 && static_cast<std::size_t>(surf.object_id) < objects.size()) {
      const auto id = static_cast<std::size_t>(surf.object_id);
      if (changes.fate[id] == 1) {
        continue;
      }
      dx = changes.moves[id][0];
      dy = changes.moves[id][1];
      Extent& e = extents[id];
      const double r = surf.shape == SurfaceShape::kCylinder ? surf.radius_m : 0.0;
      e.x0 = std::min({e.x0, surf.x0_m + dx - r, surf.x1_m + dx - r});
      e.y0 = std::min({e.y0, surf.y0_m + dy - r, surf.y1_m + dy - r});
      e.x1 = std::max({e.x1, surf.x0_m + dx + r, surf.x1_m + dx + r});
      e.y1 = std::max({e.y1, surf.y0_m + dy + r, surf.y1_m + dy + r});
      e.zmin = std::min(e.zmin, surf.z_bottom_m);
      e.zmax = std::max(e.zmax, surf.z_top_m);
    }
    surfaces.push_back(makeCast(surf, *textures, light_x, light_y, dx, dy));
  }
  // Floor shadows of objects standing on the floor: a disc offset away from the light.
  for (const Extent& e : extents) {
    if (e.x1 < e.x0 || e.zmin > 0.3 || e.zmax < 0.3) {
      continue;
    }
    const double r = 0.55 * std::max(e.x1 - e.x0, e.y1 - e.y0);
    const double off = std::min(2.0, 0.25 * e.zmax);
    shadows.push_back({0.5 * (e.x0 + e.x1) - off * light_x, 0.5 * (e.y0 + e.y1) - off * light_y,
                       std::max(0.15, r)});
  }
}

void Renderer::State::buildWallShadows(const World& world) {
  // Outdoors, walls standing on the ground shade the floor away from the light.
  if (!env.has_ceiling) {
    for (const Surface& surf : world.surfaces()) {
      if (surf.shape != SurfaceShape::kSegment || surf.object_id >= 0 ||
          surf.door_state != DoorState::kAlways || surf.z_bottom_m > 0.3 || surf.z_top_m < 0.5) {
        continue;
      }
      const double len = surf.z_top_m * kShadowLengthPerHeight;
      const double sx = -len * light_x, sy = -len * light_y;
      ShadowQuad q;
      q.x = {surf.x0_m, surf.x1_m, surf.x1_m + sx, surf.x0_m + sx};
      q.y = {surf.y0_m, surf.y1_m, surf.y1_m + sy, surf.y0_m + sy};
      double area2 = 0.0;
      for (int k = 0; k < 4; ++k) {
        const auto a = static_cast<std::size_t>(k), b = static_cast<std::size_t>((k + 1) % 4);
        area2 += q.x[a] * q.y[b] - q.x[b] * q.y[a];
      }
      if (std::abs(area2) < 1e-9) {
        continue;  // light along the wall: no shadow on the floor
      }
      if (area2 < 0.0) {
        std::swap(q.x[1], q.x[3]);
        std::swap(q.y[1], q.y[3]);
      }
      quads.push_back(q);
    }
  }
  frame_quads.resize(quads.size());
  quad_fmin.resize(quads.size());
  quad_fmax.resize(quads.size());
  row_mask.assign(static_cast<std::size_t>(camera.width), 0);
}

void Renderer::State::seedMovers(const World& world) {
  // People crossing the route at walking speed.
  const auto& route = world.route();
  if (conditions.moving_objects > 0 && route.size() >= 2) {
    std::vector<double> arc{0.0};
    for (std::size_t i = 1; i < route.size(); ++i) {
      arc.push_back(arc.back() +
                    std::hypot(route[i].x_m - route[i - 1].x_m, route[i].y_m - route[i - 1].y_m));
    }
    detail::Rng rng(detail::hash64(conditions.seed, 0x6d0e));
    const bool indoor = env.has_ceiling;
    for (int m = 0; m < conditions.moving_objects; ++m) {
      const double sarc = rng.uniform(-2.0, arc.back() + 15.0);
      std::size_t i = 1;
      while (i + 1 < arc.size() && arc[i] < sarc) {
        ++i;
      }
      const double seg = std::max(1e-9, arc[i] - arc[i - 1]);
      const double tx = (route[i].x_m - route[i - 1].x_m) / seg;
      const double ty = (route[i].y_m - route[i - 1].y_m) / seg;
      const double k = sarc - arc[i - 1];
      Mover mv;
      mv.cx = route[i - 1].x_m + k * tx;
      mv.cy = route[i - 1].y_m + k * ty;
      const double skew = rng.uniform(-0.4, 0.4);  // not exactly perpendicular
      const double nx = -ty + skew * tx, ny = tx + skew * ty;
      const double nn = std::hypot(nx, ny);
      mv.nx = nx / nn;
      mv.ny = ny / nn;
      mv.half_span = indoor ? rng.uniform(0.6, 0.9) : rng.uniform(3.0, 6.0);
      mv.speed = rng.uniform(1.1, 1.5);
      mv.phase = rng.unit();
      mv.u_off = rng.uniform(0, 10);
      movers.push_back(mv);
    }
  }
  mover_surfaces.resize(movers.size());
  frame_shadows.resize(shadows.size() + movers.size());
  shadow_fwd.resize(frame_shadows.size());
}

void Renderer::State::setUpCamera() {
  const int w = camera.width;
  f = camera.focalLength_px();
  cx = camera.principalU_px();
  cy = camera.principalV_px();
  h = camera.mount_height_m;
  col_k.resize(static_cast<std::size_t>(w));
  for (int i = 0; i < w; ++i) {
    col_k[static_cast<std::size_t>(i)] = (cx - (i + 0.5)) / f;
  }
  const double pitch = camera.pitch_deg * std::numbers::pi / 180.0;
  cos_pitch = std::cos(pitch);
  sin_pitch = std::sin(pitch);
  pitched = camera.pitch_deg != 0.0;
  const int hgt = camera.height;
  row_slope.resize(static_cast<std::size_t>(hgt));
  row_forward.resize(static_cast<std::size_t>(hgt));
  double min_forward = 1.0;  // of the rows that look ahead
  for (int j = 0; j < hgt; ++j) {
    // The ray of row j, (x, (j + 0.5 - cy) / f, 1) in the camera, in the level frame.
    const double b = ((j + 0.5) - cy) / f;
    const double forward = cos_pitch - b * sin_pitch;
    const double down = b * cos_pitch + sin_pitch;
    row_forward[static_cast<std::size_t>(j)] = forward;
    constexpr double kMinForward = 1e-6;
    if (forward > kMinForward) {
      row_slope[static_cast<std::size_t>(j)] = down / forward;
      min_forward = std::min(min_forward, forward);
    } else {  // looking past the vertical: no vertical surface ahead is seen
      row_slope[static_cast<std::size_t>(j)] = down > 0.0
                                                   ? std::numeric_limits<double>::infinity()
                                                   : -std::numeric_limits<double>::infinity();
    }
  }
  if (pitched) {
    // Row j's pixels look along level azimuth tangents col_k / forward_j: the canvas spans the
    // widest row, at the image's resolution while that fits kMaxCanvasWidthFactor widths.
    const double scale = std::min(1.0, kMaxCanvasWidthFactor * min_forward);
    canvas_f = f * scale;
    canvas_w = static_cast<int>(std::ceil(w * scale / min_forward)) + 2;
    canvas_cx = 0.5 * canvas_w;
  } else {
    canvas_f = f;
    canvas_w = w;
    canvas_cx = cx;
  }
  canvas_k.resize(static_cast<std::size_t>(canvas_w));
  for (int c = 0; c < canvas_w; ++c) {
    canvas_k[static_cast<std::size_t>(c)] = (canvas_cx - (c + 0.5)) / canvas_f;
  }
  const std::size_t canvas_size =
      pitched ? static_cast<std::size_t>(canvas_w) * static_cast<std::size_t>(hgt) : 0;
  canvas.resize(canvas_size);
  covered.resize(canvas_size);
  hits.resize(static_cast<std::size_t>(canvas_w) * kMaxHitsPerColumn);
  hit_count.resize(static_cast<std::size_t>(canvas_w));
}

void Renderer::State::seedNoise() {
  detail::Rng nrng(detail::hash64(conditions.seed, 0x9015e));
  for (auto& n : noise) {
    n = static_cast<std::int16_t>(std::lround(conditions.noise_sigma * nrng.normal()));
  }
}

bool Renderer::configure(const World& world, const CameraModel& camera,
                         const Conditions& conditions, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error != nullptr) {
      *error = why;
    }
    return false;
  };
  if (auto e = camera.validate()) {
    return fail(*e);
  }
  if (auto e = conditions.validate()) {
    return fail(*e);
  }
  if (!world.textures()) {
    return fail("world has no textures");
  }
  const Environment& env = world.environment();
  if (env.has_ceiling && camera.mount_height_m >= env.ceiling_height_m) {
    return fail("camera mount_height_m " + std::to_string(camera.mount_height_m) +
                " is not below the ceiling (" + std::to_string(env.ceiling_height_m) + " m)");
  }

  // Built aside, so that the previous configuration stays in force until this one is whole.
  auto st = std::make_unique<State>();
  State& s = *st;
  s.camera = camera;
  s.conditions = conditions;
  s.env = env;
  s.textures = world.textures();
  const double light = conditions.light_direction_deg * std::numbers::pi / 180.0;
  s.light_x = std::cos(light);
  s.light_y = std::sin(light);
  s.buildSurfaces(world);
  s.buildWallShadows(world);
  s.seedMovers(world);
  s.setUpCamera();
  s.seedNoise();
  state_ = std::move(st);
  return true;
}

namespace {

int mipLevel(double texels_per_pixel, int levels) {
  if (!(texels_per_pixel > 1.0)) {
    return 0;
  }
  const int l = static_cast<int>(std::log2(texels_per_pixel));
  return std::min(l, levels - 1);
}

std::uint32_t toFixed(double texels) {
  return static_cast<std::uint32_t>(static_cast<std::int64_t>(std::llround(texels * 65536.0)));
}

/// toFixed() truncating instead of rounding (a conversion, no libm call), for per-pixel use on
/// coordinates known to be far below 2^47 texels.
inline std::uint32_t toFixedTruncated(double texels) {
  return static_cast<std::uint32_t>(static_cast<std::int64_t>(texels * 65536.0));
}

/// ceil()/floor() of a pixel coordinate as an int, clamped first so that far-off-image values
/// (grazing surfaces, huge focal lengths) cannot overflow the conversion.
inline int ceilPx(double v) {
  return static_cast<int>(std::ceil(std::clamp(v, -1e7, 1e7)));
}
inline int floorPx(double v) {
  return static_cast<int>(std::floor(std::clamp(v, -1e7, 1e7)));
}

/// Bilinear texel at 16.16 fixed-point (u, v), already shifted by half a texel; wraps.
inline int bilinear(const std::uint8_t* data, int l2, std::uint32_t mask, std::uint32_t u,
                    std::uint32_t v) {
  const std::uint32_t u0 = (u >> 16) & mask, v0 = (v >> 16) & mask;
  const std::uint32_t u1 = (u0 + 1) & mask, v1 = (v0 + 1) & mask;
  const int fu = static_cast<int>((u >> 8) & 255u), fv = static_cast<int>((v >> 8) & 255u);
  const int top = data[(v0 << l2) | u0] * (256 - fu) + data[(v0 << l2) | u1] * fu;
  const int bot = data[(v1 << l2) | u0] * (256 - fu) + data[(v1 << l2) | u1] * fu;
  return (top * (256 - fv) + bot * fv) >> 16;
}

constexpr std::uint32_t kHalfTexel = 1u << 15;  // 0.5 in 16.16 fixed point
constexpr std::uint32_t kOneTexel = 1u << 16;

double hazeKeep(const Environment& env, double depth) {
  return env.haze_distance_m > 0.0 ? std::exp2(-depth / env.haze_distance_m) : 1.0;
}

double exposureAt(const Conditions& c, double time_s) {
  if (c.auto_exposure_step <= 0.0) {
    return 1.0;
  }
  const auto slot = static_cast<std::int64_t>(std::floor(time_s / kExposureSlot_s));
  for (int back = 0; back < kExposureLookBack; ++back) {
    const std::uint64_t hs = detail::hash64(c.seed, static_cast<std::uint64_t>(slot - back), 0xe7);
    if (detail::unitFromHash(hs) < kExposureJumpChance) {
      static constexpr std::array<double, 4> kLevels{-1.0, -0.5, 0.5, 1.0};
      return 1.0 + c.auto_exposure_step * kLevels[(hs >> 7) & 3];
    }
  }
  return 1.0;
}

}  // namespace

void Renderer::State::placeMovers(double time_s) {
  for (std::size_t m = 0; m < movers.size(); ++m) {
    const Mover& mv = movers[m];
    double ph = mv.phase + time_s * mv.speed / (4.0 * mv.half_span);
    ph -= std::floor(ph);
    const double tri = ph < 0.5 ? 4.0 * ph - 1.0 : 3.0 - 4.0 * ph;  // -1..1..-1
    Surface p;
    p.shape = SurfaceShape::kCylinder;
    p.x0_m = p.x1_m = mv.cx + tri * mv.half_span * mv.nx;
    p.y0_m = p.y1_m = mv.cy + tri * mv.half_span * mv.ny;
    p.radius_m = kPersonRadius_m;
    p.z_bottom_m = 0.0;
    p.z_top_m = kPersonHeight_m;
    p.material = Material::kPerson;
    p.texture_u_offset_m = mv.u_off;
    mover_surfaces[m] = makeCast(p, *textures, light_x, light_y, 0, 0);
  }
}

void Renderer::State::collectShadows(FrameView& v) {
  v.nshadow = 0;
  auto addShadow = [&](const ShadowDisc& d) {
    const double fwd = (d.x - v.cam.x_m) * v.c + (d.y - v.cam.y_m) * v.sn;
    if (fwd + d.r > kNear_m && fwd - d.r < 60.0) {
      frame_shadows[v.nshadow] = d;
      shadow_fwd[v.nshadow] = fwd;
      ++v.nshadow;
    }
  };
  for (const ShadowDisc& d : shadows) {
    addShadow(d);
  }
  for (const CastSurface& m : mover_surfaces) {
    addShadow({m.x0 - 0.3 * light_x, m.y0 - 0.3 * light_y, 0.35});
  }
  v.nquad = 0;
  for (std::size_t k = 0; k < quads.size(); ++k) {
    const ShadowQuad& q = quads[k];
    double fmin = 1e300, fmax = -1e300;
    for (std::size_t i = 0; i < 4; ++i) {
      const double fwd = (q.x[i] - v.cam.x_m) * v.c + (q.y[i] - v.cam.y_m) * v.sn;
      fmin = std::min(fmin, fwd);
      fmax = std::max(fmax, fwd);
    }
    if (fmax > kNear_m && fmin < kShadowRange_m) {
      frame_quads[v.nquad] = static_cast<std::uint32_t>(k);
      quad_fmin[v.nquad] = fmin;
      quad_fmax[v.nquad] = fmax;
      ++v.nquad;
    }
  }
}

FrameView Renderer::State::placeFrame(const msg::Pose2& robot, double time_s) {
  FrameView v;
  v.cam = camera.cameraPose(robot);
  v.c = std::cos(v.cam.theta_rad);
  v.sn = std::sin(v.cam.theta_rad);
  placeMovers(time_s);
  collectShadows(v);
  return v;
}

// Draws texel * keep * gain + haze * (1 - keep). The row's rays meet the plane at t times their
// level-frame direction (forward, k_i left, ±1 up or down per unit of t): a pitched row is still
// one line across the heading, at forward distance t * forward.
std::array<double, 4> Renderer::State::drawPlaneRow(std::uint8_t* row, const FrameView& v,
                                                    double ox, double oy, double t, double forward,
                                                    const Texture& tex, double tpm, double z_m,
                                                    double keep, double gain) const {
  const int w = camera.width;
  const int haze = env.haze_level;
  t = std::min(t, kMaxPlaneDepth_m);
  const int level =
      mipLevel(t / f * tpm * std::sqrt(std::max(1.0, std::abs(t * forward) / z_m)), tex.levels());
  const double tpm_l = tpm / static_cast<double>(1 << level);
  const int l2 = tex.log2Size() - level;
  const std::uint32_t mask = (1u << l2) - 1u;
  const std::uint8_t* data = tex.levelData(level);
  // Plane point of column i: camera + t * (forward * heading + k_i * left), k_i linear in i.
  const double k0 = col_k[0];
  const double px = ox + t * (forward * v.c - k0 * v.sn);
  const double py = oy + t * (forward * v.sn + k0 * v.c);
  const double step = t / f;  // k decreases by 1/f per column
  std::uint32_t u = toFixed(px * tpm_l), vv = toFixed(py * tpm_l);
  const std::uint32_t du = toFixed(step * v.sn * tpm_l), dv = toFixed(-step * v.c * tpm_l);
  const int a = static_cast<int>(std::lround(256.0 * keep * gain));
  const int b = static_cast<int>(std::lround(256.0 * haze * (1.0 - keep)));
  const bool magnified = level == 0 && step * tpm_l < 1.0;
  if (magnified) {
    // Close to the camera: bilinear, so texels do not show as blocks.
    u -= kHalfTexel;
    vv -= kHalfTexel;
    for (int i = 0; i < w; ++i) {
      row[i] = static_cast<std::uint8_t>((bilinear(data, l2, mask, u, vv) * a + b) >> 8);
      u += du;
      vv += dv;
    }
  } else {
    for (int i = 0; i < w; ++i) {
      const std::uint32_t tu = (u >> 16) & mask, tv = (vv >> 16) & mask;
      row[i] = static_cast<std::uint8_t>((data[(tv << l2) | tu] * a + b) >> 8);
      u += du;
      vv += dv;
    }
  }
  return std::array<double, 4>{px, py, step * v.sn, -step * v.c};
}

namespace {

/// The columns [t0, t1] (real-valued) where the floor row \a line (point of column i: line[0..1]
/// + i * line[2..3]) is inside disc \a d; \return false when it misses it.
bool discSpan(const ShadowDisc& d, const std::array<double, 4>& line, double& t0, double& t1) {
  const double ox = line[0] - d.x, oy = line[1] - d.y;
  const double qa = line[2] * line[2] + line[3] * line[3];
  const double qb = 2.0 * (line[2] * ox + line[3] * oy);
  const double qc = ox * ox + oy * oy - d.r * d.r;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc <= 0.0 || qa <= 0.0) {
    return false;
  }
  const double sq = std::sqrt(disc);
  t0 = (-qb - sq) / (2.0 * qa);
  t1 = (-qb + sq) / (2.0 * qa);
  return true;
}

/// The columns [t0, t1] within [0, w - 1] where the floor row \a line is inside the CCW quad
/// \a q; \return false when it misses it.
bool quadSpan(const ShadowQuad& q, const std::array<double, 4>& line, int w, double& t0,
              double& t1) {
  // Inside the CCW quad: cross(edge, p - vertex) >= 0 for all four edges, each linear in the
  // column i.
  t0 = 0.0;
  t1 = w - 1.0;
  for (std::size_t e = 0; e < 4 && t0 <= t1; ++e) {
    const std::size_t n = (e + 1) % 4;
    const double ex = q.x[n] - q.x[e], ey = q.y[n] - q.y[e];
    const double a = ex * (line[1] - q.y[e]) - ey * (line[0] - q.x[e]);
    const double b = ex * line[3] - ey * line[2];
    if (std::abs(b) < 1e-15) {
      if (a < 0.0) {
        t1 = -1.0;
      }
    } else if (b > 0.0) {
      t0 = std::max(t0, -a / b);
    } else {
      t1 = std::min(t1, -a / b);
    }
  }
  return t0 <= t1;
}

}  // namespace

void Renderer::State::shadeFloorRow(std::uint8_t* row, const FrameView& v,
                                    const std::array<double, 4>& line, double depth) {
  const int w = camera.width;
  int lo = w, hi = -1;
  auto mark = [&](double t0, double t1) {
    const int i0 = std::max(0, ceilPx(t0));
    const int i1 = std::min(w - 1, floorPx(t1));
    for (int i = i0; i <= i1; ++i) {
      row_mask[static_cast<std::size_t>(i)] = 1;
    }
    lo = std::min(lo, i0);
    hi = std::max(hi, i1);
  };
  double t0 = 0.0, t1 = 0.0;
  for (std::size_t k = 0; k < v.nshadow; ++k) {
    const ShadowDisc& d = frame_shadows[k];
    if (std::abs(shadow_fwd[k] - depth) > d.r) {
      continue;
    }
    if (discSpan(d, line, t0, t1)) {
      mark(t0, t1);
    }
  }
  for (std::size_t k = 0; k < v.nquad; ++k) {
    if (depth < quad_fmin[k] || depth > quad_fmax[k]) {
      continue;
    }
    if (quadSpan(quads[frame_quads[k]], line, w, t0, t1)) {
      mark(t0, t1);
    }
  }
  for (int i = lo; i <= hi; ++i) {
    if (row_mask[static_cast<std::size_t>(i)] != 0) {
      row[i] = static_cast<std::uint8_t>((row[i] * kShadowFactor) >> 8);
      row_mask[static_cast<std::size_t>(i)] = 0;
    }
  }
}

void Renderer::State::drawPlanes(const FrameView& v, std::span<std::uint8_t> out) {
  const int w = camera.width, hgt = camera.height;
  const Texture& floor_tex = textures->texture(env.floor);
  const Texture& ceil_tex = textures->texture(Material::kCeiling);
  const Texture& sky_tex = textures->texture(Material::kSky);
  const double floor_tpm = materialTexelsPerMetre(env.floor);
  const double ceil_tpm = materialTexelsPerMetre(Material::kCeiling);
  for (int j = 0; j < hgt; ++j) {
    std::uint8_t* row = out.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(w);
    // Row j's rays, scaled by f: (f * k, dv cos p + f sin p down, f cos p - dv sin p forward).
    const double dv_image = (j + 0.5) - cy;
    const double dv = dv_image * cos_pitch + f * sin_pitch;
    const double forward = row_forward[static_cast<std::size_t>(j)];
    if (dv > 1e-9) {
      const double t = f * h / dv;
      const double depth = t * forward;  // the row's forward distance on the floor
      const auto line = drawPlaneRow(row, v, v.cam.x_m, v.cam.y_m, t, forward, floor_tex, floor_tpm,
                                     h, hazeKeep(env, std::abs(depth)), 1.0);
      shadeFloorRow(row, v, line, depth);
    } else if (dv < -1e-9 && env.has_ceiling) {
      const double zc = env.ceiling_height_m - h;
      (void)drawPlaneRow(row, v, v.cam.x_m, v.cam.y_m, f * zc / -dv, forward, ceil_tex, ceil_tpm,
                         zc, 1.0, 1.0);
    } else if (dv < -1e-9) {
      // Sky: a cloud layer 1 unit up seen from a fixed origin, so it rotates with the heading
      // but never translates (it is at infinity); it fades into the haze at the horizon.
      const double t = f / -dv;
      const double keep = std::exp2(-std::abs(t * forward) / kSkyHazeUnits);
      (void)drawPlaneRow(row, v, 0.0, 0.0, t, forward, sky_tex, kSkyTexelsPerUnit, 1.0, keep,
                         1.0 - kSkyDarkening * keep);
    } else {
      std::memset(row, env.haze_level, static_cast<std::size_t>(w));
    }
  }
}

void Renderer::State::addHit(int col, double depth, double u_m, double shade,
                             const CastSurface* surf) {
  Hit* hs = hits.data() + static_cast<std::size_t>(col) * kMaxHitsPerColumn;
  int& n = hit_count[static_cast<std::size_t>(col)];
  const Hit hit{static_cast<float>(depth), u_m, static_cast<float>(shade), surf};
  if (n < kMaxHitsPerColumn) {
    hs[n++] = hit;
    return;
  }
  int far = 0;
  for (int k = 1; k < n; ++k) {
    if (hs[k].depth > hs[far].depth) {
      far = k;
    }
  }
  if (hit.depth < hs[far].depth) {
    hs[far] = hit;
  }
}

void Renderer::State::castSegment(const CastSurface& cs, const FrameView& v) {
  const msg::Pose2& cam = v.cam;
  if (cs.one_sided && (cam.x_m - cs.x0) * cs.nx + (cam.y_m - cs.y0) * cs.ny >= 0) {
    return;  // a back face: the camera is on the inner (left) side of the outline
  }
  double fa, la, fb, lb;
  v.toCam(cs.x0, cs.y0, fa, la);
  v.toCam(cs.x1, cs.y1, fb, lb);
  if (fa < kNear_m && fb < kNear_m) {
    return;
  }
  const double dfa = fb - fa, dla = lb - la;
  double ca_f = fa, ca_l = la, cb_f = fb, cb_l = lb;
  if (fa < kNear_m) {
    const double t = (kNear_m - fa) / dfa;
    ca_f = kNear_m;
    ca_l = la + t * dla;
  } else if (fb < kNear_m) {
    const double t = (kNear_m - fa) / dfa;
    cb_f = kNear_m;
    cb_l = la + t * dla;
  }
  const double ua = canvas_cx - canvas_f * ca_l / ca_f, ub = canvas_cx - canvas_f * cb_l / cb_f;
  const int i0 = std::max(0, ceilPx(std::min(ua, ub) - 0.5));
  const int i1 = std::min(canvas_w - 1, floorPx(std::max(ua, ub) - 0.5));
  if (i0 > i1) {
    return;
  }
  // The camera is on the +normal side when (camera - p0) . n > 0.
  const double side = (cam.x_m - cs.x0) * cs.nx + (cam.y_m - cs.y0) * cs.ny;
  const double shade = side >= 0 ? cs.shade_pos : cs.shade_neg;
  for (int i = i0; i <= i1; ++i) {
    const double k = canvas_k[static_cast<std::size_t>(i)];
    const double denom = dfa * k - dla;
    if (std::abs(denom) < 1e-12) {
      continue;
    }
    const double t = (la - fa * k) / denom;
    if (t < -1e-9 || t > 1.0 + 1e-9) {
      continue;
    }
    const double depth = fa + t * dfa;
    if (depth < kNear_m) {
      continue;
    }
    addHit(i, depth, t * cs.length + cs.u_off, shade, &cs);
  }
}

void Renderer::State::castCylinder(const CastSurface& cs, const FrameView& v) {
  double fc, lc;
  v.toCam(cs.x0, cs.y0, fc, lc);
  const double d2 = fc * fc + lc * lc;
  const double r2 = cs.r * cs.r;
  if (d2 <= r2 * 1.0001 || fc < -cs.r) {
    return;
  }
  const double alpha = std::atan2(lc, fc);
  const double beta = std::asin(cs.r / std::sqrt(d2));
  constexpr double kEdge = 0.5 * std::numbers::pi - 1e-6;
  const double lo = std::max(alpha - beta, -kEdge), hi = std::min(alpha + beta, kEdge);
  if (lo >= hi) {
    return;
  }
  const double ua = canvas_cx - canvas_f * std::tan(hi), ub = canvas_cx - canvas_f * std::tan(lo);
  const int i0 = std::max(0, ceilPx(ua - 0.5));
  const int i1 = std::min(canvas_w - 1, floorPx(ub - 0.5));
  for (int i = i0; i <= i1; ++i) {
    const double k = canvas_k[static_cast<std::size_t>(i)];
    const double qa = 1.0 + k * k, qb = fc + k * lc, qc = d2 - r2;
    const double disc = qb * qb - qa * qc;
    if (disc < 0.0) {
      continue;
    }
    const double depth = (qb - std::sqrt(disc)) / qa;
    if (depth < kNear_m) {
      continue;
    }
    // Normal at the hit, back in the world frame.
    const double rf = (depth - fc) / cs.r, rl = (depth * k - lc) / cs.r;
    const double nx = rf * v.c - rl * v.sn, ny = rf * v.sn + rl * v.c;
    const double u_m = std::atan2(ny, nx) * cs.r + cs.u_off;
    addHit(i, depth, u_m, shadeFor(nx, ny, light_x, light_y), &cs);
  }
}

void Renderer::State::castSurfaces(const FrameView& v) {
  std::fill(hit_count.begin(), hit_count.end(), 0);
  auto cast = [&](const CastSurface& cs) {
    if (cs.shape == SurfaceShape::kSegment) {
      castSegment(cs, v);
    } else {
      castCylinder(cs, v);
    }
  };
  for (const CastSurface& cs : surfaces) {
    cast(cs);
  }
  for (const CastSurface& cs : mover_surfaces) {
    cast(cs);
  }
}

bool Renderer::State::hitRows(const Hit& hit, int& j0, int& j1) const {
  const int hgt = camera.height;
  const CastSurface& cs = *hit.surface;
  const double depth = static_cast<double>(hit.depth);
  if (pitched) {  // the rows whose ray meets the surface's height range at this depth
    const double* slope_begin = row_slope.data();
    const double* slope_end = slope_begin + hgt;
    j0 = static_cast<int>(std::lower_bound(slope_begin, slope_end, (h - cs.z1) / depth) -
                          slope_begin);
    j1 = static_cast<int>(std::lower_bound(slope_begin, slope_end, (h - cs.z0) / depth) -
                          slope_begin);
  } else {
    const double inv = f / depth;
    const double vtop = cy - (cs.z1 - h) * inv, vbot = cy - (cs.z0 - h) * inv;
    j0 = std::max(0, ceilPx(vtop - 0.5));
    j1 = std::min(hgt, ceilPx(vbot - 0.5));
  }
  return j0 < j1;
}

HitTexels Renderer::State::hitTexels(const Hit& hit) const {
  const CastSurface& cs = *hit.surface;
  const double depth = static_cast<double>(hit.depth);
  const Texture& tex = *cs.texture;
  HitTexels tx;
  tx.level = mipLevel(depth / f * cs.texels_per_m, tex.levels());
  tx.tpm_l = cs.texels_per_m / static_cast<double>(1 << tx.level);
  tx.l2 = tex.log2Size() - tx.level;
  tx.mask = (1u << tx.l2) - 1u;
  tx.data = tex.levelData(tx.level);
  tx.ufix = toFixed(hit.u_m * tx.tpm_l);
  tx.tu = (tx.ufix >> 16) & tx.mask;
  const double keep = hazeKeep(env, depth);
  const int haze = env.haze_level;
  tx.ga = static_cast<int>(std::lround(256.0 * static_cast<double>(hit.shade) * keep));
  tx.gb = static_cast<int>(std::lround(256.0 * haze * (1.0 - keep)));
  return tx;
}

void Renderer::State::paintOnCanvas(const Hit& hit, const HitTexels& tx, int col, int j0, int j1) {
  const CastSurface& cs = *hit.surface;
  const double depth = static_cast<double>(hit.depth);
  const double inv = f / depth;
  const std::size_t stride = static_cast<std::size_t>(canvas_w);
  const std::size_t start = static_cast<std::size_t>(j0) * stride + static_cast<std::size_t>(col);
  std::uint8_t* p = canvas.data() + start;
  std::uint8_t* mark_at = covered.data() + start;
  const bool magnified = tx.level == 0 && tx.tpm_l / inv < 1.0;
  // Texture row of image row j: the height h - depth * row_slope[j] below the top.
  const double v0 = (cs.z1 + cs.v_off - h) * tx.tpm_l;
  const double dv_per_slope = depth * tx.tpm_l;
  const double* slope = row_slope.data() + j0;
  // Every painted row's slope is finite, and its height within the surface's: v stays within
  // a surface height of texels, far from overflowing the conversion.
  if (magnified) {
    for (int j = j0; j < j1; ++j) {
      const std::uint32_t v = toFixedTruncated(v0 + dv_per_slope * *slope++) - kHalfTexel;
      *p = static_cast<std::uint8_t>(
          (bilinear(tx.data, tx.l2, tx.mask, tx.ufix - kHalfTexel, v) * tx.ga + tx.gb) >> 8);
      *mark_at = 1;
      p += stride;
      mark_at += stride;
    }
  } else {
    for (int j = j0; j < j1; ++j) {
      const std::uint32_t v = toFixedTruncated(v0 + dv_per_slope * *slope++);
      *p = static_cast<std::uint8_t>(
          (tx.data[(((v >> 16) & tx.mask) << tx.l2) | tx.tu] * tx.ga + tx.gb) >> 8);
      *mark_at = 1;
      p += stride;
      mark_at += stride;
    }
  }
}

void Renderer::State::paintInImage(const Hit& hit, const HitTexels& tx, int col, int j0, int j1,
                                   std::uint8_t* out) const {
  const int w = camera.width;
  const CastSurface& cs = *hit.surface;
  const double depth = static_cast<double>(hit.depth);
  const double inv = f / depth;
  std::uint8_t* p = out + static_cast<std::size_t>(j0) * static_cast<std::size_t>(w) +
                    static_cast<std::size_t>(col);
  std::uint32_t v = toFixed(((cs.z1 + cs.v_off - h) + ((j0 + 0.5) - cy) / inv) * tx.tpm_l);
  const std::uint32_t dv = toFixed(tx.tpm_l / inv);
  if (tx.level == 0 && dv < kOneTexel) {
    // Close to the camera: bilinear, so texels do not show as blocks.
    v -= kHalfTexel;
    for (int j = j0; j < j1; ++j) {
      *p = static_cast<std::uint8_t>(
          (bilinear(tx.data, tx.l2, tx.mask, tx.ufix - kHalfTexel, v) * tx.ga + tx.gb) >> 8);
      p += w;
      v += dv;
    }
  } else {
    for (int j = j0; j < j1; ++j) {
      *p = static_cast<std::uint8_t>(
          (tx.data[(((v >> 16) & tx.mask) << tx.l2) | tx.tu] * tx.ga + tx.gb) >> 8);
      p += w;
      v += dv;
    }
  }
}

// Into the image, or for a pitched camera into the canvas, whose row j covers the heights
// h - depth * row_slope[j] of image row j.
void Renderer::State::paintColumns(std::span<std::uint8_t> out) {
  if (pitched) {
    std::fill(covered.begin(), covered.end(), std::uint8_t{0});
  }
  for (int i = 0; i < canvas_w; ++i) {
    Hit* hs = hits.data() + static_cast<std::size_t>(i) * kMaxHitsPerColumn;
    const int n = hit_count[static_cast<std::size_t>(i)];
    for (int a = 1; a < n; ++a) {  // insertion sort, farthest first
      const Hit x = hs[a];
      int b = a - 1;
      while (b >= 0 && hs[b].depth < x.depth) {
        hs[b + 1] = hs[b];
        --b;
      }
      hs[b + 1] = x;
    }
    for (int k = 0; k < n; ++k) {
      int j0 = 0;
      int j1 = 0;
      if (!hitRows(hs[k], j0, j1)) {
        continue;
      }
      const HitTexels tx = hitTexels(hs[k]);
      if (pitched) {
        paintOnCanvas(hs[k], tx, i, j0, j1);
      } else {
        paintInImage(hs[k], tx, i, j0, j1, out.data());
      }
    }
  }
}

// Each image pixel takes the canvas pixel its level direction falls in, where a surface was
// painted. Image row j's pixel i looks along the level azimuth tangent col_k[i] / forward_j,
// i.e. canvas column canvas_cx + (i + 0.5 - cx) * canvas_f / (f * forward_j).
void Renderer::State::resampleCanvas(std::span<std::uint8_t> out) const {
  const int w = camera.width, hgt = camera.height;
  const int cw = canvas_w;
  for (int j = 0; j < hgt; ++j) {
    const double forward = row_forward[static_cast<std::size_t>(j)];
    if (!std::isfinite(row_slope[static_cast<std::size_t>(j)])) {
      continue;  // looking past the vertical: nothing was painted
    }
    const double scale = canvas_f / (f * forward);  // canvas columns per image column
    const double offset = canvas_cx - cx * scale;
    // Image columns whose canvas column is within the canvas.
    const int i0 = std::max(0, ceilPx(-offset / scale - 0.5));
    const int i1 = std::min(w - 1, floorPx((cw - offset) / scale - 0.5));
    const std::size_t row = static_cast<std::size_t>(j) * static_cast<std::size_t>(cw);
    const std::uint8_t* src = canvas.data() + row;
    const std::uint8_t* cov = covered.data() + row;
    std::uint8_t* dst = out.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(w);
    for (int i = i0; i <= i1; ++i) {
      const int col = static_cast<int>(offset + (i + 0.5) * scale);  // ≥ 0 here
      if (col < cw && cov[col] != 0) {
        dst[i] = src[col];
      }
    }
  }
}

void Renderer::State::applySensor(double time_s, std::span<std::uint8_t> out) {
  const double exposure = exposureAt(conditions, time_s);
  if (exposure != lut_exposure) {
    const double g = conditions.illumination_gain * exposure;
    for (int x = 0; x < 256; ++x) {
      const double y = 255.0 * g * std::pow(x / 255.0, conditions.gamma);
      lut[static_cast<std::size_t>(x)] =
          static_cast<std::uint8_t>(std::clamp(std::lround(y), 0L, 255L));
    }
    lut_exposure = exposure;
  }
  if (conditions.noise_sigma > 0.0) {
    detail::Rng rng(detail::hash64(conditions.seed, std::bit_cast<std::uint64_t>(time_s), 0x5e450));
    std::size_t idx = 0;
    const std::size_t total = out.size();
    while (idx < total) {
      std::uint64_t r = rng.next();
      for (int q = 0; q < 5 && idx < total; ++q, ++idx) {
        const int nv = noise[r & (kNoiseTableSize - 1)];
        r >>= 12;
        out[idx] = static_cast<std::uint8_t>(std::clamp(lut[out[idx]] + nv, 0, 255));
      }
    }
  } else {
    for (auto& px : out) {
      px = lut[px];
    }
  }
}

bool Renderer::render(const msg::Pose2& robot, double time_s, std::span<std::uint8_t> out) {
  if (!state_) {
    return false;
  }
  State& s = *state_;
  const int w = s.camera.width, hgt = s.camera.height;
  if (out.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(hgt)) {
    return false;
  }
  if (!std::isfinite(robot.x_m) || !std::isfinite(robot.y_m) || !std::isfinite(robot.theta_rad) ||
      !std::isfinite(time_s) || std::abs(robot.x_m) > 1e6 || std::abs(robot.y_m) > 1e6) {
    return false;
  }
  const FrameView v = s.placeFrame(robot, time_s);
  s.drawPlanes(v, out);
  s.castSurfaces(v);
  s.paintColumns(out);
  if (s.pitched) {
    s.resampleCanvas(out);
  }
  s.applySensor(time_s, out);
  return true;
}

const CameraModel& Renderer::camera() const {
  static const CameraModel kDefault;
  return state_ ? state_->camera : kDefault;
}

bool Renderer::configured() const {
  return state_ != nullptr;
}

}  // namespace divsnav::sim
