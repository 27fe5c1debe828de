#pragma once

#include <cstddef>

#include "solver/chain.hpp"
#include "solver/types.hpp"

namespace legik {

//! Pure functions for the joint constraints; the conventions are documented in chain.hpp.

//! The orthonormal pair (right, up) perpendicular to a unit reference direction.
struct SwingBasis {
  Vec3 right;
  Vec3 up;
};

[[nodiscard]] SwingBasis swing_basis(const Vec3& reference, const Mat3& frame) noexcept;
//! The reference direction of segment i: the parent direction, or -up of the frame for segment 0.
[[nodiscard]] Vec3 segment_reference(const JointArray<Vec3>& directions, std::size_t segment,
                                     const Mat3& frame) noexcept;

//! Swing (radians, x = right, y = up) of a unit direction about a unit reference.
[[nodiscard]] Vec2 swing_of(const Vec3& direction, const Vec3& reference,
                            const SwingBasis& basis) noexcept;
[[nodiscard]] Vec3 direction_from_swing(const Vec2& swing, const Vec3& reference,
                                        const SwingBasis& basis) noexcept;

//! The four-angle cone: the swing itself when inside the quadrant's ellipse, else the nearest
//! point of that quadrant's quarter-ellipse (semi-axes in radians from the limit's degrees).
[[nodiscard]] Vec2 clamp_swing_to_cone(const Vec2& swing, const JointLimit& limit) noexcept;
//! How far outside the cone a swing is, in radians (0 inside).
[[nodiscard]] double cone_violation(const Vec2& swing, const JointLimit& limit) noexcept;

//! Hinge flexion (radians, (-pi, pi]) of a direction projected into the hinge plane.
[[nodiscard]] double hinge_angle(const Vec3& direction, const Vec3& reference,
                                 const SwingBasis& basis) noexcept;
//! The direction projected into the hinge plane, its flexion clamped to [min_rad, max_rad].
[[nodiscard]] Vec3 project_hinge(const Vec3& direction, const Vec3& reference,
                                 const SwingBasis& basis, double min_rad, double max_rad) noexcept;

//! Flexion range of a hinge joint in radians (the limit's when active, else [0, pi]).
struct HingeRange {
  double min_rad;
  double max_rad;
};
[[nodiscard]] HingeRange hinge_range(const JointLimit& limit) noexcept;

//! Applies segment i's constraint (its joint's kind and limit) to a unit direction.
[[nodiscard]] Vec3 constrain_direction(const Chain& chain, std::size_t segment,
                                       const Vec3& direction, const Vec3& reference,
                                       const Mat3& frame) noexcept;
//! The inverse of joint `segment + 1`'s constraint, used when placing segments tip-to-root: bends
//! segment `segment`'s direction toward one from which `child` (segment + 1) would satisfy its
//! joint's constraint. Approximate (the cone mirrored, the hinge axis taken from the child); the
//! root-outward pass enforces the exact constraint.
[[nodiscard]] Vec3 reverse_constrain_direction(const Chain& chain, std::size_t segment,
                                               const Vec3& direction, const Vec3& child,
                                               const Mat3& frame) noexcept;
//! Some segment of the chain is constrained: an active limit or a hinge joint.
[[nodiscard]] bool has_constraints(const Chain& chain) noexcept;
//! Segment i's direction (satisfying its constraint) lies on the constraint's boundary, within
//! `slack` radians: at a hinge bound, or at the cone's edge (swing scaled by 1 + slack outside).
//! False for an unconstrained segment.
[[nodiscard]] bool on_limit(const Chain& chain, std::size_t segment, const Vec3& direction,
                            const Vec3& reference, const Mat3& frame, double slack) noexcept;
//! Angle (radians) by which segment i violates its constraint (0 when satisfied).
[[nodiscard]] double constraint_violation(const Chain& chain, std::size_t segment,
                                          const Vec3& direction, const Vec3& reference,
                                          const Mat3& frame) noexcept;

}  // namespace legik
