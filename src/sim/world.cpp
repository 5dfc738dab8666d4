#include "divsnav/sim/world.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "world_random.h"

namespace divsnav::sim {

std::optional<WorldPreset> parseWorldPreset(std::string_view name) {
  if (name == "corridor") {
    return WorldPreset::kCorridor;
  }
  if (name == "entrance") {
    return WorldPreset::kEntrance;
  }
  if (name == "parking") {
    return WorldPreset::kParking;
  }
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

namespace {

using detail::Rng;

struct Vec2 {
  double x = 0.0, y = 0.0;
};
Vec2 operator+(Vec2 a, Vec2 b) {
  return {a.x + b.x, a.y + b.y};
}
Vec2 operator-(Vec2 a, Vec2 b) {
  return {a.x - b.x, a.y - b.y};
}
Vec2 operator*(double k, Vec2 a) {
  return {k * a.x, k * a.y};
}
double dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}
double norm(Vec2 a) {
  return std::hypot(a.x, a.y);
}
Vec2 unit(Vec2 a) {
  return (1.0 / norm(a)) * a;
}
Vec2 leftOf(Vec2 d) {
  return {-d.y, d.x};
}

/// The route polyline, extended at both ends, with arc-length queries.
class Path {
 public:
  explicit Path(std::vector<Vec2> pts) : p_(std::move(pts)) {
    s_.push_back(0.0);
    for (std::size_t i = 1; i < p_.size(); ++i) {
      s_.push_back(s_.back() + norm(p_[i] - p_[i - 1]));
    }
  }
  [[nodiscard]] double length() const { return s_.back(); }
  [[nodiscard]] const std::vector<Vec2>& points() const { return p_; }
  [[nodiscard]] const std::vector<double>& arc() const { return s_; }
  /// Point and unit tangent at arc length s (clamped).
  void at(double s, Vec2& point, Vec2& tangent) const {
    s = std::clamp(s, 0.0, length());
    std::size_t i = 1;
    while (i + 1 < s_.size() && s_[i] < s) {
      ++i;
    }
    const double seg = s_[i] - s_[i - 1];
    const double t = seg > 0.0 ? (s - s_[i - 1]) / seg : 0.0;
    tangent = unit(p_[i] - p_[i - 1]);
    point = p_[i - 1] + t * (p_[i] - p_[i - 1]);
  }
  /// Point at arc length s, offset d to the left.
  [[nodiscard]] Vec2 offsetAt(double s, double d) const {
    Vec2 p, t;
    at(s, p, t);
    return p + d * leftOf(t);
  }
  /// Distance from q to the polyline, metres.
  [[nodiscard]] double distance(Vec2 q) const {
    double best = 1e300;
    for (std::size_t i = 1; i < p_.size(); ++i) {
      const Vec2 d = p_[i] - p_[i - 1];
      const double len2 = dot(d, d);
      const double t = len2 > 0 ? std::clamp(dot(q - p_[i - 1], d) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, norm(q - (p_[i - 1] + t * d)));
    }
    return best;
  }
  /// Offset polyline (left positive) with mitred joins.
  [[nodiscard]] std::vector<Vec2> offset(double d) const {
    std::vector<Vec2> out;
    for (std::size_t i = 0; i < p_.size(); ++i) {
      Vec2 n;
      if (i == 0) {
        n = leftOf(unit(p_[1] - p_[0]));
      } else if (i + 1 == p_.size()) {
        n = leftOf(unit(p_[i] - p_[i - 1]));
      } else {
        const Vec2 n1 = leftOf(unit(p_[i] - p_[i - 1]));
        const Vec2 n2 = leftOf(unit(p_[i + 1] - p_[i]));
        Vec2 m = n1 + n2;
        const double len = norm(m);
        m = len > 1e-9 ? (1.0 / len) * m : n1;
        n = (1.0 / std::max(0.35, dot(m, n1))) * m;
      }
      out.push_back(p_[i] + d * n);
    }
    return out;
  }

 private:
  std::vector<Vec2> p_;
  std::vector<double> s_;
};

/// Douglas-Peucker: drops points closer than \a tolerance_m to the simplified line, so dense
/// polylines (a point every few centimetres) become long straight legs and sampled arcs.
std::vector<Vec2> simplify(const std::vector<Vec2>& pts, double tolerance_m) {
  std::vector<bool> keep(pts.size(), false);
  keep.front() = keep.back() = true;
  std::vector<std::pair<std::size_t, std::size_t>> stack{{0, pts.size() - 1}};
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    const Vec2 d = pts[b] - pts[a];
    const double len = norm(d);
    double worst = -1.0;
    std::size_t at = a;
    for (std::size_t i = a + 1; i < b; ++i) {
      const Vec2 q = pts[i] - pts[a];
      const double dist = len > 1e-12 ? std::abs(q.x * d.y - q.y * d.x) / len : norm(q);
      if (dist > worst) {
        worst = dist;
        at = i;
      }
    }
    if (worst > tolerance_m) {
      keep[at] = true;
      stack.push_back({a, at});
      stack.push_back({at, b});
    }
  }
  std::vector<Vec2> out;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (keep[i]) {
      out.push_back(pts[i]);
    }
  }
  return out;
}

Surface segment(Vec2 a, Vec2 b, double z0, double z1, Material m, double u_off = 0.0,
                double v_off = 0.0) {
  Surface s;
  s.shape = SurfaceShape::kSegment;
  s.x0_m = a.x;
  s.y0_m = a.y;
  s.x1_m = b.x;
  s.y1_m = b.y;
  s.z_bottom_m = z0;
  s.z_top_m = z1;
  s.material = m;
  s.texture_u_offset_m = u_off;
  s.texture_v_offset_m = v_off;
  return s;
}

Surface cylinder(Vec2 c, double r, double z0, double z1, Material m, double u_off = 0.0) {
  Surface s;
  s.shape = SurfaceShape::kCylinder;
  s.x0_m = c.x;
  s.y0_m = c.y;
  s.x1_m = c.x;
  s.y1_m = c.y;
  s.radius_m = r;
  s.z_bottom_m = z0;
  s.z_top_m = z1;
  s.material = m;
  s.texture_u_offset_m = u_off;
  return s;
}

/// Four faces of a box centred at c, \a along metres along unit direction d, \a across across.
std::vector<Surface> box(Vec2 c, Vec2 d, double along, double across, double z0, double z1,
                         Material m, double u_off) {
  const Vec2 a = 0.5 * along * d;
  const Vec2 b = 0.5 * across * leftOf(d);
  const Vec2 p0 = c - a - b, p1 = c + a - b, p2 = c + a + b, p3 = c - a + b;  // CCW
  std::vector<Surface> faces{segment(p0, p1, z0, z1, m, u_off),
                             segment(p1, p2, z0, z1, m, u_off + along),
                             segment(p2, p3, z0, z1, m, u_off + along + across),
                             segment(p3, p0, z0, z1, m, u_off + 2 * along + across)};
  for (Surface& f : faces) {
    f.one_sided = true;  // the inside of a box is never seen
  }
  return faces;
}

class Builder {
 public:
  Builder(World& w, const Path& path, double route_start_s, double route_end_s, std::uint64_t seed)
      : w_(w), path_(path), s0_(route_start_s), s1_(route_end_s), rng_(seed) {}

  Rng& rng() { return rng_; }
  const Path& path() const { return path_; }
  double routeStart() const { return s0_; }
  double routeEnd() const { return s1_; }

  void structure(const Surface& s) { w_.addStructure(s); }
  /// Adds an object unless it would stand within \a clearance_m of the (extended) route, which
  /// happens near turns, where one leg's roadside is the next leg's lane. Returns -1 then.
  int object(Vec2 at, std::vector<Surface> s, bool removable = true,
             double clearance_m = kClearance_m) {
    for (const Surface& f : s) {
      if (closestToPath(f) < clearance_m) {
        return -1;
      }
    }
    return w_.addObject(WorldObject{at.x, at.y, removable}, std::move(s));
  }
  [[nodiscard]] double closestToPath(const Surface& f) const {
    if (f.shape == SurfaceShape::kCylinder) {
      return path_.distance({f.x0_m, f.y0_m}) - f.radius_m;
    }
    const Vec2 a{f.x0_m, f.y0_m}, b{f.x1_m, f.y1_m};
    const int n = 1 + static_cast<int>(norm(b - a) / 0.2);
    double best = 1e300;
    for (int k = 0; k <= n; ++k) {
      best = std::min(best, path_.distance(a + (static_cast<double>(k) / n) * (b - a)));
    }
    return best;
  }
  static constexpr double kClearance_m = 1.2;

  void tree(Vec2 c) {
    const double trunk_h = rng_.uniform(1.8, 3.0);
    const double crown_r = rng_.uniform(0.9, 2.0);
    const double crown_h = rng_.uniform(2.0, 4.5);
    const double u = rng_.uniform(0, 10);
    // A crown of three tiers narrowing upwards, over a trunk that reaches into it.
    object(c, {cylinder(c, rng_.uniform(0.1, 0.22), 0.0, trunk_h + 0.5, Material::kBark, u),
               cylinder(c, crown_r, trunk_h, trunk_h + 0.5 * crown_h, Material::kFoliage, u),
               cylinder(c, 0.8 * crown_r, trunk_h + 0.5 * crown_h, trunk_h + 0.8 * crown_h,
                        Material::kFoliage, u + 3),
               cylinder(c, 0.5 * crown_r, trunk_h + 0.8 * crown_h, trunk_h + crown_h,
                        Material::kFoliage, u + 6)});
  }
  void pole(Vec2 c, double height, double radius) {
    object(c, {cylinder(c, radius, 0.0, height, Material::kMetal, rng_.uniform(0, 10))});
  }
  void sign(Vec2 c, Vec2 facing_dir) {
    const Vec2 along = leftOf(facing_dir);
    const double w = rng_.uniform(0.4, 0.8);
    object(c, {cylinder(c, 0.04, 0.0, 2.2, Material::kMetal),
               segment(c - 0.5 * w * along, c + 0.5 * w * along, 1.5, 1.5 + rng_.uniform(0.4, 0.8),
                       Material::kPoster, rng_.uniform(0, 5))});
  }
  void car(Vec2 c, Vec2 length_dir) {
    const double len = rng_.uniform(4.0, 4.8), wid = rng_.uniform(1.7, 1.9);
    // Body: the car texture's top rows on the sides (wheels from the rear end), the front
    // texture on the ends; cabin: the texture's window rows (from 2.4 m down in the tile).
    auto body = box(c, length_dir, len, wid, 0.2, 0.95, Material::kCar, 0.0);
    body[0].texture_u_offset_m = body[2].texture_u_offset_m = 0.0;
    for (std::size_t end : {1u, 3u}) {  // box() faces 1 and 3 are the car's ends
      body[end].material = Material::kCarFront;
      body[end].texture_u_offset_m = 0.0;
    }
    auto cabin = box(c - rng_.uniform(0.0, 0.4) * length_dir, length_dir, len * 0.55, wid * 0.9,
                     0.95, rng_.uniform(1.4, 1.55), Material::kCar, rng_.uniform(0, 5));
    for (auto& s : cabin) {
      s.texture_v_offset_m = 2.4;
    }
    body.insert(body.end(), cabin.begin(), cabin.end());
    object(c, std::move(body));
  }
  void building(Vec2 c, Vec2 d, double along, double across, double height) {
    for (const auto& s :
         box(c, d, along, across, 0.0, height, Material::kFacade, rng_.uniform(0, 50))) {
      Surface f = s;
      f.texture_v_offset_m = rng_.uniform(0, 8);
      structure(f);
    }
  }
  /// Far buildings all around the extended path: on a jittered grid, wherever a cell is
  /// between \a min_lateral and \a max_lateral metres from the path (turns included), so the
  /// view ends on buildings in every direction.
  void skyline(double min_lateral, double max_lateral, double spacing) {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const Vec2& p : path_.points()) {
      x0 = std::min(x0, p.x);
      y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x);
      y1 = std::max(y1, p.y);
    }
    const double m = max_lateral + spacing;
    for (double y = y0 - m; y <= y1 + m; y += spacing) {
      for (double x = x0 - m; x <= x1 + m; x += spacing) {
        const Vec2 c{x + rng_.uniform(-0.3, 0.3) * spacing, y + rng_.uniform(-0.3, 0.3) * spacing};
        const double along = rng_.uniform(10, 25), across = rng_.uniform(10, 20);
        const double height = rng_.uniform(8, 40);
        // Blocks aligned with the start of the route, a few turned.
        const Vec2 d0 = path_.points()[1] - path_.points()[0];
        const double yaw =
            std::atan2(d0.y, d0.x) + (rng_.chance(0.25) ? rng_.uniform(-0.6, 0.6) : 0.0);
        const bool wanted = rng_.chance(0.85);
        const double d = path_.distance(c);
        if (!wanted || d - 0.5 * std::hypot(along, across) < min_lateral || d > max_lateral) {
          continue;
        }
        building(c, {std::cos(yaw), std::sin(yaw)}, along, across, height);
      }
    }
  }

 private:
  World& w_;
  const Path& path_;
  double s0_, s1_;
  Rng rng_;
};

/// A corridor wall along one offset polyline: plaster with doors, posters and furniture.
constexpr double kCorridorClearance_m = 0.85;
constexpr double kRouteTolerance_m = 0.03;    // the layout follows the route this closely
constexpr double kMaxRouteLength_m = 2000.0;  // bounds the world's size and generation time

/// \a offset_m: distance of the wall from the route; furniture keeps kCorridorClearance_m free.
void corridorWall(Builder& b, const std::vector<Vec2>& line, double side, double offset_m,
                  double height) {
  const double room = offset_m - kCorridorClearance_m;  // depth furniture may take
  Rng& rng = b.rng();
  double u_base = rng.uniform(0, 10);
  for (std::size_t i = 1; i < line.size(); ++i) {
    const Vec2 a = line[i - 1], e = line[i];
    const double len = norm(e - a);
    const Vec2 d = unit(e - a);
    const Vec2 inward = -side * leftOf(d);  // from the wall towards the corridor centre
    auto at = [&](double t) { return a + t * d; };
    double t = 1.0;  // keep clear of the mitred corners
    double wall_from = 0.0;
    // Features only where the segment is long enough to be clear of the mitred corners.
    while (len > 4.0 && t < len - 3.0) {
      t += rng.uniform(0.6, 3.0);
      if (t > len - 3.0) {
        break;
      }
      const double pick = rng.unit();
      if (pick < 0.35) {
        // A door: cut the wall, a lintel above, the leaf (closed) or the room behind (open).
        const double w = 0.9, h = 2.1;
        b.structure(
            segment(at(wall_from), at(t), 0.0, height, Material::kPlaster, u_base + wall_from));
        b.structure(segment(at(t), at(t + w), h, height, Material::kPlaster, u_base + t));
        Surface leaf = segment(at(t), at(t + w), 0.0, h, Material::kDoor, rng.uniform(0, 1));
        leaf.door_state = DoorState::kClosedOnly;
        b.structure(leaf);
        const Vec2 back = -rng.uniform(2.5, 4.0) * inward;
        const double r0 = t - rng.uniform(0.5, 2.0), r1 = t + w + rng.uniform(0.5, 2.0);
        for (Surface s : {segment(at(r0) + back, at(r1) + back, 0.0, height,
                                  Material::kRoomInterior, rng.uniform(0, 5)),
                          segment(at(r0), at(r0) + back, 0.0, height, Material::kRoomInterior),
                          segment(at(r1), at(r1) + back, 0.0, height, Material::kRoomInterior),
                          segment(at(t), at(t) + (-w) * inward, 0.0, h, Material::kDoor)}) {
          s.door_state = DoorState::kOpenOnly;
          b.structure(s);
        }
        t += w;
        wall_from = t;
      } else if (pick < 0.7) {
        const double w = rng.uniform(0.4, 1.0), z0 = rng.uniform(1.0, 1.4);
        const Vec2 off = 0.015 * inward;
        b.object(at(t + 0.5 * w) + off,
                 {segment(at(t) + off, at(t + w) + off, z0, z0 + rng.uniform(0.5, 0.9),
                          Material::kPoster, rng.uniform(0, 10), rng.uniform(0, 1))},
                 true, kCorridorClearance_m - 0.05);
        t += w;
      } else if (pick < 0.85 && room >= 0.2) {
        const double w = rng.uniform(0.4, 1.2), dpt = std::min(room - 0.02, rng.uniform(0.3, 0.45));
        const Vec2 c = at(t + 0.5 * w) + (0.5 * dpt + 0.02) * inward;
        b.object(
            c,
            box(c, d, w, dpt, 0.0, rng.uniform(0.7, 1.9), Material::kFurniture, rng.uniform(0, 10)),
            true, kCorridorClearance_m - 0.05);
        t += w;
      } else if (pick < 0.93 && room >= 0.32) {
        const double r = std::min(0.5 * room - 0.01, rng.uniform(0.15, 0.25));
        const Vec2 c = at(t + 0.25) + (r + 0.01) * inward;
        b.object(c,
                 {cylinder(c, r, 0.0, rng.uniform(0.4, 0.9), Material::kMetal, rng.uniform(0, 5))},
                 true, kCorridorClearance_m - 0.05);
        t += 0.5;
      } else if (room >= 0.3) {
        // Pillar standing out of the wall (fixed structure).
        const Vec2 c = at(t + 0.2) + 0.15 * inward;
        for (const Surface& s :
             box(c, d, 0.4, 0.3, 0.0, height, Material::kConcrete, rng.uniform(0, 5))) {
          b.structure(s);
        }
        t += 0.4;
      }
    }
    b.structure(segment(at(wall_from), e, 0.0, height, Material::kPlaster, u_base + wall_from));
    u_base += len;
  }
}

void buildCorridor(Builder& b, World& w, Environment& env) {
  Rng& rng = b.rng();
  const double left = rng.uniform(1.0, 1.8), right = rng.uniform(1.0, 1.8);
  const double height = rng.uniform(2.5, 3.0);
  env.floor = Material::kFloorTiles;
  env.has_ceiling = true;
  env.ceiling_height_m = height;
  env.haze_distance_m = 0.0;
  const auto l = b.path().offset(left);
  const auto r = b.path().offset(-right);
  corridorWall(b, l, 1.0, left, height);
  corridorWall(b, r, -1.0, right, height);
  // End walls with a window-like brick panel.
  b.structure(segment(l.front(), r.front(), 0.0, height, Material::kBrick));
  b.structure(segment(l.back(), r.back(), 0.0, height, Material::kBrick));
  (void)w;
}

void buildEntrance(Builder& b, Environment& env) {
  Rng& rng = b.rng();
  env.floor = Material::kPaving;
  env.has_ceiling = false;
  env.haze_distance_m = 120.0;
  env.haze_level = 205;
  const Path& path = b.path();
  const double side = rng.chance(0.5) ? 1.0 : -1.0;
  // The main building along one side, with an entrance near the route's middle.
  const double facade_d = rng.uniform(6.0, 10.0);
  const auto line = path.offset(side * facade_d);
  const double fh = rng.uniform(8.0, 14.0);
  double u = rng.uniform(0, 20);
  for (std::size_t i = 1; i < line.size(); ++i) {
    Surface s = segment(line[i - 1], line[i], 0.0, fh, Material::kFacade, u, rng.uniform(0, 8));
    b.structure(s);
    u += norm(line[i] - line[i - 1]);
  }
  {
    const double s_mid = 0.5 * (b.routeStart() + b.routeEnd()) + rng.uniform(-3, 3);
    Vec2 p, t;
    path.at(s_mid, p, t);
    const Vec2 n = leftOf(t);
    const Vec2 c = p + side * (facade_d - 0.05) * n;
    Surface leaf = segment(c - 1.5 * t, c + 1.5 * t, 0.0, 2.6, Material::kDoor);
    leaf.door_state = DoorState::kClosedOnly;
    b.structure(leaf);
    Surface open = segment(c - 1.5 * t, c + 1.5 * t, 0.0, 2.6, Material::kRoomInterior);
    open.door_state = DoorState::kOpenOnly;
    b.structure(open);
    // Canopy on two pillars (skipped where a turn brings the route close).
    b.object(
        c,
        {cylinder(p - 2.5 * t + side * (facade_d - 2.5) * n, 0.25, 0.0, 3.5, Material::kConcrete),
         cylinder(p + 2.5 * t + side * (facade_d - 2.5) * n, 0.25, 0.0, 3.5, Material::kConcrete),
         segment(c - 3.0 * t - side * 2.8 * n, c + 3.0 * t - side * 2.8 * n, 3.2, 3.8,
                 Material::kConcrete)},
        false);
  }
  // Street furniture and trees along both sides.
  for (double s = 0.0; s < path.length(); s += rng.uniform(1.5, 4.0)) {
    const double sd = rng.chance(0.5) ? 1.0 : -1.0;
    const double max_lat = sd == side ? facade_d - 1.0 : 9.0;
    const double lat = rng.uniform(1.5, std::max(2.0, max_lat));
    Vec2 p, t;
    path.at(s, p, t);
    const Vec2 c = p + sd * lat * leftOf(t);
    const double pick = rng.unit();
    if (pick < 0.3) {
      b.tree(c);
    } else if (pick < 0.5) {
      b.pole(c, rng.uniform(3.0, 6.0), rng.uniform(0.05, 0.1));
    } else if (pick < 0.7) {
      b.object(c, {cylinder(c, 0.1, 0.0, 0.9, Material::kConcrete, rng.uniform(0, 5))});
    } else if (pick < 0.82) {
      b.sign(c, -sd * leftOf(t));
    } else if (pick < 0.92) {
      b.object(c, box(c, t, rng.uniform(1.5, 2.0), 0.5, 0.0, 0.5, Material::kConcrete,
                      rng.uniform(0, 5)));
    } else {
      b.object(c, box(c, t, rng.uniform(2.0, 6.0), 0.8, 0.0, 1.0, Material::kFoliage,
                      rng.uniform(0, 5)));
    }
  }
  // A low wall / hedge line on the open side.
  const auto hedge = path.offset(-side * rng.uniform(10.0, 14.0));
  for (std::size_t i = 1; i < hedge.size(); ++i) {
    b.structure(segment(hedge[i - 1], hedge[i], 0.0, 1.2, Material::kBrick));
  }
  b.skyline(25.0, 70.0, 25.0);
}

void buildParking(Builder& b, Environment& env) {
  Rng& rng = b.rng();
  env.floor = Material::kAsphalt;
  env.has_ceiling = false;
  env.haze_distance_m = 140.0;
  env.haze_level = 200;
  const Path& path = b.path();
  const double aisle = rng.uniform(2.8, 3.6);  // from the route to the car fronts
  for (double side : {1.0, -1.0}) {
    for (int row = 0; row < 2; ++row) {
      const double front = aisle + row * rng.uniform(8.5, 10.0);
      for (double s = rng.uniform(0, 2); s < path.length(); s += rng.uniform(2.4, 2.8)) {
        if (rng.chance(0.25)) {
          continue;  // empty bay
        }
        Vec2 p, t;
        path.at(s, p, t);
        const Vec2 n = leftOf(t);
        const double len_half = 2.3;
        const Vec2 c = p + side * (front + len_half + rng.uniform(-0.3, 0.3)) * n;
        const double yaw = rng.uniform(-0.08, 0.08);
        const Vec2 dir = unit(n + yaw * t);
        b.car(c, dir);
      }
    }
  }
  for (double s = rng.uniform(0, 10); s < path.length(); s += rng.uniform(15, 25)) {
    for (double side : {1.0, -1.0}) {
      Vec2 p, t;
      path.at(s, p, t);
      b.pole(p + side * (aisle + 5.2) * leftOf(t), rng.uniform(6, 9), 0.12);
    }
  }
  for (double s = 0.0; s < path.length(); s += rng.uniform(5, 12)) {
    const double side = rng.chance(0.5) ? 1.0 : -1.0;
    Vec2 p, t;
    path.at(s, p, t);
    b.tree(p + side * rng.uniform(aisle + 15.0, aisle + 19.0) * leftOf(t));
  }
  b.skyline(30.0, 110.0, 28.0);
}

}  // namespace

std::optional<World> World::generate(const WorldConfig& config, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<World> {
    if (error != nullptr) {
      *error = why;
    }
    return std::nullopt;
  };
  std::vector<Vec2> pts;
  for (const msg::Pose2& p : config.route) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) {
      return fail("world route has a non-finite point");
    }
    if (pts.empty() || norm(Vec2{p.x_m, p.y_m} - pts.back()) > 1e-6) {
      pts.push_back({p.x_m, p.y_m});
    }
  }
  if (pts.size() < 2) {
    return fail("world route needs at least 2 distinct points");
  }
  if (pts.size() > 100000) {
    return fail("world route has more than 100000 points");
  }
  double length_m = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    length_m += norm(pts[i] - pts[i - 1]);
  }
  if (length_m > kMaxRouteLength_m) {
    return fail("world route is " + std::to_string(length_m) + " m long; at most " +
                std::to_string(static_cast<int>(kMaxRouteLength_m)) + " m are supported");
  }
  std::shared_ptr<const TextureSet> textures;
  if (config.texture_dir.empty()) {
    textures = TextureSet::procedural(config.seed);
  } else {
    textures = TextureSet::fromDirectory(config.texture_dir, config.seed, error);
    if (!textures) {
      return std::nullopt;
    }
  }
  // Extend the route so the world reaches well beyond both ends (the camera sees far ahead).
  const double extension = config.preset == WorldPreset::kCorridor ? 25.0 : 60.0;
  const Vec2 d0 = unit(pts[1] - pts[0]);
  const Vec2 d1 = unit(pts.back() - pts[pts.size() - 2]);
  std::vector<Vec2> ext;
  ext.push_back(pts.front() - extension * d0);
  ext.insert(ext.end(), pts.begin(), pts.end());
  ext.push_back(pts.back() + extension * d1);
  const Path path(simplify(ext, kRouteTolerance_m));

  World w = empty(Environment{}, std::move(textures));
  w.route_.clear();
  for (const Vec2& p : pts) {
    w.route_.push_back({p.x, p.y, 0.0});
  }
  Builder b(w, path, extension, path.length() - extension,
            detail::hash64(config.seed, static_cast<std::uint64_t>(config.preset), 0xb01d));
  switch (config.preset) {
    case WorldPreset::kCorridor:
      buildCorridor(b, w, w.environment_);
      break;
    case WorldPreset::kEntrance:
      buildEntrance(b, w.environment_);
      break;
    case WorldPreset::kParking:
      buildParking(b, w.environment_);
      break;
  }
  return w;
}

}  // namespace divsnav::sim
