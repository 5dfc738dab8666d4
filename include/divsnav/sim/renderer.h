#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "divsnav/sim/camera_model.h"
#include "divsnav/sim/conditions.h"
#include "divsnav/sim/world.h"

namespace divsnav::sim {

/// \brief Draws what the robot's camera sees in a World: a per-column ray caster.
///
/// Vertical surfaces (segments, cylinders) are intersected per image column and painted far
/// to near (at most 48 per column, the nearest kept) with perspective-correct, mip-mapped,
/// nearest-texel lookups; floor and ceiling are cast per row; the sky is a cloud layer seen from
/// a fixed origin, so it rotates with the heading but shows no parallax, fading into the haze
/// at the horizon. Then shading from Conditions::light_direction_deg, floor shadows, haze,
/// gamma/gain, auto-exposure and sensor noise. The geometry is CameraModel::project()'s, pitch
/// included (a rotated pinhole): a pixel is covered when its centre is. A level camera casts
/// its image columns directly; a pitched one draws floor, ceiling and sky per image row
/// exactly (a row of a camera without roll meets a horizontal plane in a line across the
/// heading) and casts vertical surfaces per column of a level canvas whose row j holds image
/// row j's rays; each pixel then takes the canvas column nearest its level azimuth (within half
/// a canvas column; canvas columns are image-column sized unless the view is steep enough to
/// need more than four image widths of canvas, when they get coarser).
///
/// Cost per 640x480 frame on one core: about 1 ms (corridor, entrance) to 2 ms (parking) level,
/// 1.3 (parking) to 1.6 (corridor) times that pitched.
///
/// Not modelled: shadows on vertical surfaces (walls only shade by their own orientation),
/// inter-reflections, lens distortion, blur and vignetting, motion blur, rolling shutter;
/// mip levels are picked per column/row without blending between levels; people are textured
/// cylinders that walk through anything, the robot included.
///
/// State machine: Unconfigured --configure()--> Configured; configure() may be called again
/// (e.g. per traversal with new Conditions). render() refuses to work when Unconfigured.
///
/// Thread safety: one Renderer per thread; render() is allocation-free, lock-free and does no
/// I/O (real-time safe in that sense), configure() allocates. Not copyable (large buffers).
class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// \brief Prepares drawing \a world through \a camera under \a conditions: applies removals,
  /// moves and door states, seeds the movers, sizes every buffer. Not real-time safe.
  /// The Renderer keeps its own copy of what it needs (the World may be destroyed after).
  /// \param[out] error one-line reason when the camera or the conditions are invalid; the
  /// previous configuration (if any) then stays in force.
  [[nodiscard]] bool configure(const World& world, const CameraModel& camera,
                               const Conditions& conditions, std::string* error);

  /// \brief Renders the view from \a robot at simulation time \a time_s (movers, exposure
  /// jumps and noise depend on it) into \a out: width*height gray pixels, row-major, no padding.
  /// \return false (out untouched) when not configured, out.size() != width*height, or the
  /// pose or time is not finite (or the pose is more than 1000 km out).
  /// Real-time safe: no allocation, lock or I/O.
  [[nodiscard]] bool render(const msg::Pose2& robot, double time_s, std::span<std::uint8_t> out);

  /// \brief The camera given to configure() (a default CameraModel before that). Real-time safe.
  [[nodiscard]] const CameraModel& camera() const;
  /// \brief True after a successful configure(). Real-time safe.
  [[nodiscard]] bool configured() const;

 private:
  /// Everything configure() builds, and configure()'s steps and render()'s phases as its
  /// member functions (renderer.cpp).
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace divsnav::sim
