#pragma once

#include <optional>
#include <string>

#include "divsnav/sim/world_types.h"

namespace divsnav::sim {

/// \brief The simulated webcam: an ideal pinhole camera mounted on the robot.
///
/// Geometry: the optical centre sits forward_offset_m ahead of the robot centre along its
/// heading, mount_height_m above the floor; the optical axis is horizontal along the heading.
/// Pixel coordinates are continuous: u grows to the right, v downwards, pixel (i, j) covers
/// [i, i+1) x [j, j+1) and its centre is (i + 0.5, j + 0.5). Principal point
/// (principalU_px(), principalV_px()), focal length focalLength_px() (square pixels).
///
/// \b Pitch approximation: a pitch is modelled as a vertical shift of the principal point by
/// -f * tan(pitch) (looking down, pitch > 0, moves the horizon up in the image), not as a true
/// rotation. Vertical world lines therefore stay vertical in the image, which is what the
/// column ray caster needs. It is exact at the image's centre row and a good approximation for
/// the few degrees a webcam is tilted; project() and Renderer::render() use the same model.
///
/// Plain value type; all methods are const, allocation-free and real-time safe.
struct CameraModel {
  int width = 640;                ///< image width, pixels (> 0)
  int height = 480;               ///< image height, pixels (> 0)
  double hfov_deg = 60.0;         ///< horizontal field of view, degrees, in (1, 170)
  double mount_height_m = 0.5;    ///< optical centre above the floor, metres (> 0)
  double pitch_deg = 0.0;         ///< > 0 looks down, degrees, |pitch| < 60
  double forward_offset_m = 0.0;  ///< optical centre ahead of the robot centre, metres

  /// \brief Focal length, pixels: (width / 2) / tan(hfov / 2).
  [[nodiscard]] double focalLength_px() const;
  /// \brief Principal point column, pixels (width / 2).
  [[nodiscard]] double principalU_px() const;
  /// \brief Principal point row including the pitch shift, pixels: height/2 - f*tan(pitch).
  [[nodiscard]] double principalV_px() const;

  /// \brief Projects the world point (x, y, z up), metres, seen from \a robot, to pixel (u, v).
  /// \return false (u, v untouched) when the point is not in front of the camera (depth along
  /// the optical axis below 1 mm). A true result does not mean the pixel is inside the image.
  [[nodiscard]] bool project(const Pose2D& robot, double x, double y, double z, double& u,
                             double& v) const;

  /// \brief Position of the optical centre in the world for \a robot, metres.
  [[nodiscard]] Pose2D cameraPose(const Pose2D& robot) const;

  /// \brief Checks the fields; returns a one-line reason when one is out of range.
  [[nodiscard]] std::optional<std::string> validate() const;
};

}  // namespace divsnav::sim
