#pragma once

#include "solver/chain.hpp"
#include "solver/types.hpp"

namespace legik {

//! Forward kinematics of a chain: positions from unit segment directions or from joint swings
//! (the angle convention of chain.hpp). Every joint is placed as parent + direction * length, so
//! lengths are exact up to rounding.

void place_joints(const Chain& chain, const Vec3& root, const JointArray<Vec3>& directions,
                  JointArray<Vec3>& joints) noexcept;
//! Swings -> unit segment directions (each swing relative to its parent segment's direction).
void directions_from_swings(const Chain& chain, const Mat3& frame, const JointArray<Vec2>& swings,
                            JointArray<Vec3>& directions) noexcept;
void forward_kinematics(const Chain& chain, const Vec3& root, const Mat3& frame,
                        const JointArray<Vec2>& swings, JointArray<Vec3>& joints) noexcept;

//! Unit segment directions of joint positions; false when a segment is degenerate or not finite.
[[nodiscard]] bool directions_from_joints(const Chain& chain, const JointArray<Vec3>& joints,
                                          JointArray<Vec3>& directions) noexcept;
//! The inverse of directions_from_swings.
void swings_from_directions(const Chain& chain, const Mat3& frame,
                            const JointArray<Vec3>& directions, JointArray<Vec2>& swings) noexcept;

//! max_i | |joint i+1 - joint i| - lengths[i] | in metres.
[[nodiscard]] double max_length_error(const Chain& chain, const JointArray<Vec3>& joints) noexcept;

}  // namespace legik
