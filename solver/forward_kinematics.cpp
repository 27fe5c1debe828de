#include "solver/forward_kinematics.hpp"

#include <algorithm>
#include <cmath>

#include "solver/constraints.hpp"

namespace legik {

void place_joints(const Chain& chain, const Vec3& root, const JointArray<Vec3>& directions,
                  JointArray<Vec3>& joints) noexcept {
  joints[0] = root;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    joints[i + 1] = joints[i] + directions[i] * chain.lengths[i];
  }
}

void directions_from_swings(const Chain& chain, const Mat3& frame, const JointArray<Vec2>& swings,
                            JointArray<Vec3>& directions) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 reference = segment_reference(directions, i, frame);
    directions[i] = direction_from_swing(swings[i], reference, swing_basis(reference, frame));
  }
}

void forward_kinematics(const Chain& chain, const Vec3& root, const Mat3& frame,
                        const JointArray<Vec2>& swings, JointArray<Vec3>& joints) noexcept {
  JointArray<Vec3> directions;
  directions_from_swings(chain, frame, swings, directions);
  place_joints(chain, root, directions, joints);
}

bool directions_from_joints(const Chain& chain, const JointArray<Vec3>& joints,
                            JointArray<Vec3>& directions) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 v = joints[i + 1] - joints[i];
    const double n = v.norm();
    if (!std::isfinite(n) || n < 1e-12) return false;
    directions[i] = v / n;
  }
  return true;
}

void swings_from_directions(const Chain& chain, const Mat3& frame,
                            const JointArray<Vec3>& directions, JointArray<Vec2>& swings) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 reference = segment_reference(directions, i, frame);
    swings[i] = swing_of(directions[i], reference, swing_basis(reference, frame));
  }
}

double max_length_error(const Chain& chain, const JointArray<Vec3>& joints) noexcept {
  double worst = 0.0;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const double e = std::abs((joints[i + 1] - joints[i]).norm() - chain.lengths[i]);
    worst = std::isnan(e) ? e : std::max(worst, e);
    if (std::isnan(worst)) return worst;
  }
  return worst;
}

}  // namespace legik
