#include "solver/fabrik_solver.hpp"

#include "solver/constraints.hpp"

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
    const Vec3 u = unit_or(joints_[i] - joints_[i + 1], -directions_[i]);
    joints_[i] = joints_[i + 1] + u * chain.lengths[i];
  }
  joints_[0] = targets.root;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Vec3 u = unit_or(joints_[i + 1] - joints_[i], directions_[i]);
    const Vec3 reference = segment_reference(directions_, i, targets.frame);
    directions_[i] = constrain_direction(chain, i, u, reference, targets.frame);
    joints_[i + 1] = joints_[i] + directions_[i] * chain.lengths[i];
  }
}

}  // namespace legik
