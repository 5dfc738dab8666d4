#pragma once

#include <optional>
#include <string>

#include "divsnav/sim/world_types.h"

namespace divsnav::sim {

/// \brief The simulated webcam: an ideal pinhole camera mounted on the robot.
///
/// Geometry: the optical centre sits forward_offset_m ahead of the robot centre along its
/// heading, mount_height_m above the floor; the optical axis points along the heading, tilted
/// down by pitch_deg (a rotation about the camera's horizontal axis; no roll, no yaw against
/// the heading). A point forward f_m, left l_m and down d_m from the optical centre (robot
/// frame) is at depth z = f_m cos p + d_m sin p along the optical axis and
/// u = cx − focal · l_m / z, v = cy + focal · (d_m cos p − f_m sin p) / z.
/// Pixel coordinates are continuous: u grows to the right, v downwards, pixel (i, j) covers
/// [i, i+1) x [j, j+1) and its centre is (i + 0.5, j + 0.5). Principal point (width / 2,
/// height / 2), focal length focalLength_px() (square pixels). A pitched camera sees vertical
/// world lines converge: off the image centre they lean.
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
  /// \brief Principal point row, pixels (height / 2): where the optical axis meets the image.
  [[nodiscard]] double principalV_px() const;

  /// \brief Projects the world point (x, y, z up), metres, seen from \a robot, to pixel (u, v).
  /// \return false (u, v untouched) when the point is not in front of the camera (depth along
  /// the optical axis below 1 mm). A true result does not mean the pixel is inside the image.
  [[nodiscard]] bool project(const msg::Pose2& robot, double x, double y, double z, double& u,
                             double& v) const;

  /// \brief Position of the optical centre in the world for \a robot, metres.
  [[nodiscard]] msg::Pose2 cameraPose(const msg::Pose2& robot) const;

  /// \brief Checks the fields; returns a one-line reason when one is out of range.
  [[nodiscard]] std::optional<std::string> validate() const;
};

}  // namespace divsnav::sim
