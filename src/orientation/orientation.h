// Pedestrian head and body orientation from a 3D pose (paper Sec. IV-C, eqs. (3)-(4)) and the
// paper's conversion of an orientation vector to an angle in [0, 360) (Sec. VI-A).
//
// Inputs:  core::Pose3D world landmarks (BlazePose GHUM world frame: metres, origin at the hip
//          centre, x to the image right, y down, z away from the camera; docs/ORIENTATION.md
//          shows how this was checked on vtest.avi).
// Outputs: OrientationLine (a point and a unit direction in that frame) and the paper's angle.
//
// The paper's angle convention (Sec. VI-A, "angle with (-1, 0, 0), clockwise, third and fourth
// quadrants 180-360"), in the ground plane (x, z) seen from above with the camera at the bottom:
//
//                      90  (facing away from the camera, +z)
//                       |
//     0 (facing -x,  ---+---  180 (facing +x, image right)
//        image left)    |
//                      270 (facing the camera, -z)
//
// i.e. angle = atan2(z, -x) wrapped to [0, 360): the inner-product angle with (-1, 0, 0) for
// z >= 0 and 360 minus it for z < 0 (the plane's third and fourth quadrants).
//
// No allocation, no I/O; every function is pure and thread-safe.
#pragma once

#include <opencv2/core/types.hpp>
#include <optional>

#include "core/types.h"

namespace p2cws::orientation {

// A half-line in the pose world frame: origin (metres) + t * direction (unit), t > 0.
struct OrientationLine {
  cv::Point3d origin_world_m;
  cv::Point3d direction_world;  // unit length
};

struct OrientationConfig {
  // Below this length (metres^2 for the eq. (4) cross product, metres for the head vector) the
  // landmarks are degenerate (collapsed shoulders, a person seen exactly edge-on to the camera
  // in a broken pose) and no orientation is returned.
  double min_body_normal_m2 = 1e-6;
  double min_head_vector_m = 1e-4;
};

// eq. (4): the normal of the plane through the left shoulder, the right shoulder and the hip
// centre, (s_l - h_m) x (s_r - h_m), through the centroid of the three joints. With BlazePose's
// anatomical left/right and a right-handed x-right/y-down/z-away frame it points out of the
// chest (the facing direction). nullopt when degenerate.
std::optional<OrientationLine> BodyOrientation(const core::Pose3D& pose,
                                               const OrientationConfig& config = {});

// eq. (3): the line from the middle of the head to the middle of the eyes. BlazePose has no
// head-top or jaw landmark; the middle of the two ears stands in for (head + jaw) / 2 (both lie
// on the head's vertical axis, midway between face and back of the head).
std::optional<OrientationLine> HeadOrientation(const core::Pose3D& pose,
                                               const OrientationConfig& config = {});

// Both orientations of a pose and their paper angles: eqs. (3)-(4) then PaperAngleDeg — the one
// place that chain is written.
struct PoseOrientation {
  std::optional<OrientationLine> body, head;
  std::optional<double> body_deg, head_deg;
};
PoseOrientation OrientationOf(const core::Pose3D& pose, const OrientationConfig& config = {});

// The paper's angle of a direction in the world frame (see the diagram above), degrees in
// [0, 360). nullopt when the direction has no horizontal (x, z) component.
std::optional<double> PaperAngleDeg(const cv::Point3d& direction_world);

// The inverse for tests and plots: the unit horizontal direction of a paper angle.
cv::Point3d DirectionFromPaperAngle(double angle_deg);

// Wraps any angle to [0, 360).
double WrapDeg(double angle_deg);

// A short human-readable name of the nearest of the 8 principal directions, e.g.
// "towards camera", "away-left" (for logs and the CLI).
const char* FacingName(double paper_angle_deg);

}  // namespace p2cws::orientation
