#include "solver/ccd_solver.hpp"

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"
#include "solver/solve_support.hpp"

namespace legik {

namespace {

void place_from(const Chain& chain, std::size_t first, const JointArray<Vec3>& directions,
                JointArray<Vec3>& joints) noexcept {
  for (std::size_t j = first; j + 1 < chain.joint_count; ++j) {
    joints[j + 1] = joints[j] + directions[j] * chain.lengths[j];
  }
}

}  // namespace

Quat CcdSolver::joint_rotation(const Chain& chain, const ChainTargets& targets, std::size_t i,
                               const Vec3& reference) const noexcept {
  Vec3 to_tip = joints_[chain.joint_count - 1] - joints_[i];
  Vec3 to_target = targets.tip - joints_[i];
  if (chain.kinds[i] == JointKind::Hinge) {
    // A hinge turns only about its axis: align the projections onto the hinge plane.
    const Vec3 axis = swing_basis(reference, targets.frame).right;
    to_tip -= to_tip.dot(axis) * axis;
    to_target -= to_target.dot(axis) * axis;
  }
  if (to_tip.norm() < 1e-12 || to_target.norm() < 1e-12) return Quat::Identity();
  return Quat::FromTwoVectors(to_tip, to_target);
}

void CcdSolver::iterate(const Chain& chain, const ChainTargets& targets) noexcept {
  const std::size_t n = chain.joint_count;
  for (std::size_t i = n - 1; i-- > 0;) {
    const Vec3 reference = segment_reference(directions_, i, targets.frame);
    const Quat q = joint_rotation(chain, targets, i, reference);
    for (std::size_t j = i; j + 1 < n; ++j) directions_[j] = (q * directions_[j]).normalized();
    directions_[i] = constrain_direction(chain, i, directions_[i], reference, targets.frame);
    place_from(chain, i, directions_, joints_);
  }
  constrain_all(chain, targets.frame, directions_);
  place_joints(chain, targets.root, directions_, joints_);
}

}  // namespace legik
