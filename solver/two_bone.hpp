#pragma once

#include "solver/constraints.hpp"
#include "solver/types.hpp"

namespace legik {

//! Two-bone geometry shared by the analytic solver and the hinge step of fabrik.

//! Unit part of `candidate` perpendicular to the unit axis; false when (nearly) collinear.
[[nodiscard]] bool perpendicular_unit(const Vec3& candidate, const Vec3& axis, Vec3& out) noexcept;

//! The circle of middle-joint positions of bones l0, l1 from `root` to `end`: centre
//! root + along * axis, radius, in the plane normal to axis.
struct KneeCircle {
  Vec3 axis;
  double along;
  double radius;
  double distance;  //!< |end - root| clamped into the annulus [|l0 - l1|, l0 + l1]
};
//! `fallback_axis` (unit) is used when end == root.
[[nodiscard]] KneeCircle knee_circle(const Vec3& root, const Vec3& end, double l0, double l1,
                                     const Vec3& fallback_axis) noexcept;

//! The unit circle direction w (knee = centre + radius * w) for which the second bone lies in the
//! hinge plane of the first (a Hinge middle joint, chain.hpp), preferring the solution whose
//! flexion is inside `range`; false when no such direction exists.
[[nodiscard]] bool hinge_bend(const KneeCircle& circle, double l0, double l1, const Mat3& frame,
                              const HingeRange& range, Vec3& out) noexcept;

}  // namespace legik
