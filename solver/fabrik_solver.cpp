#include "solver/fabrik_solver.hpp"

#include "solver/constraints.hpp"
#include "solver/two_bone.hpp"

namespace legik {

namespace {

//! Unit vector of v, or `fallback` when v is (nearly) zero.
Vec3 unit_or(const Vec3& v, const Vec3& fallback) noexcept {
  const double n = v.norm();
  return n > 1e-12 ? Vec3(v / n) : fallback;
}

}  // namespace

void FabrikSolver::iterate(const Chain& chain, const ChainTargets& targets) noexcept {
  const std::size_t n = chain.joint_count;
  joints_[n - 1] = targets.tip;
  for (std::size_t i = n - 1; i-- > 0;) {
    Vec3 d = unit_or(joints_[i + 1] - joints_[i], directions_[i]);
    if (i > 0) d = constrain_direction(chain, i, d, directions_[i - 1], targets.frame);
    if (i + 2 < n) d = reverse_constrain_direction(chain, i, d, directions_[i + 1], targets.frame);
    directions_[i] = d;
    joints_[i] = joints_[i + 1] - d * chain.lengths[i];
  }
  joints_[0] = targets.root;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    Vec3 u = unit_or(joints_[i + 1] - joints_[i], directions_[i]);
    if (i + 2 < n && chain.kinds[i + 1] == JointKind::Hinge) u = hinge_step(chain, targets, i, u);
    const Vec3 reference = segment_reference(directions_, i, targets.frame);
    directions_[i] = constrain_direction(chain, i, u, reference, targets.frame);
    joints_[i + 1] = joints_[i] + directions_[i] * chain.lengths[i];
  }
}

Vec3 FabrikSolver::hinge_step(const Chain& chain, const ChainTargets& targets, std::size_t i,
                              const Vec3& u) noexcept {
  // Where FABRIK would put the joint after the hinge, then the knee turned about the line from
  // joint i to it so that the hinge plane holds exactly.
  const Vec3 knee = joints_[i] + u * chain.lengths[i];
  const Vec3 next = knee + unit_or(joints_[i + 2] - knee, directions_[i + 1]) * chain.lengths[i + 1];
  const KneeCircle c = knee_circle(joints_[i], next, chain.lengths[i], chain.lengths[i + 1], u);
  Vec3 w;
  if (!hinge_bend(c, chain.lengths[i], chain.lengths[i + 1], targets.frame,
                  hinge_range(chain.limits[i + 1]), w)) {
    return u;
  }
  joints_[i + 2] = next;
  return (c.along * c.axis + c.radius * w).normalized();
}

}  // namespace legik
