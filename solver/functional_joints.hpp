#pragma once

// Functional joint centres and axes from the poses of two rigid segments over a calibration
// window: SCoRE (Ehrig, Taylor, Duda & Heller 2006, "A survey of formal methods for determining
// the centre of rotation of ball joints", J Biomech 39:2798) and SARA (Ehrig, Taylor, Duda &
// Heller 2007, "A survey of formal methods for determining functional joint axes", J Biomech
// 40:2150). Both solve the same least-squares system: a point fixed in both segments,
//   R_a(f) c_a + t_a(f) = R_b(f) c_b + t_b(f)   for every frame f,
// unknowns x = [c_a; c_b] (6). SCoRE takes the full solution (a ball joint: one point); SARA reads
// the axis off the right singular vector of the smallest singular value (a hinge: every point of
// the axis solves the system) and takes the least-norm point of the remaining five directions.

#include <span>

#include "solver/rigid_fit.hpp"
#include "solver/types.hpp"

namespace legik {

struct FunctionalJoint {
  Vec3 in_a = Vec3::Zero();    //!< the joint point in segment a's frame (metres)
  Vec3 in_b = Vec3::Zero();    //!< the same point in segment b's frame
  Vec3 axis_a = Vec3::UnitX(); //!< unit: the least-determined direction (the SARA axis) in a's frame
  Vec3 axis_b = Vec3::UnitX(); //!< the same in b's frame
  //! How well the window's motion excites each direction: sqrt(2 lambda / N) for the smallest
  //! (ball) and second smallest (hinge) eigenvalue of the 6x6 normal matrix over N frames, about
  //! the rms spread of the relative rotation about that direction, in radians.
  double excitation_ball = 0.0;
  double excitation_hinge = 0.0;
  double rms_residual = 0.0;   //!< metres: rms |R_a c_a + t_a - R_b c_b - t_b| of the chosen point
};

//! SCoRE: the full least-squares solution (a ball joint). `a` and `b` are the same frames' poses.
//! Throws std::invalid_argument with fewer than 10 frames or unequal spans.
[[nodiscard]] FunctionalJoint fit_score(std::span<const RigidPose> a, std::span<const RigidPose> b);
//! SARA: the axis, and the least-norm point on it (closest, in the two frames together, to the
//! two clusters' centroids, the frames' origins); move along axis_a / axis_b together to pick
//! another point of the axis. Same throws as fit_score.
[[nodiscard]] FunctionalJoint fit_sara(std::span<const RigidPose> a, std::span<const RigidPose> b);

}  // namespace legik
