#include "tests/solver/conformance_support.hpp"

#include <cmath>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"

namespace legik::test {

ChainTargets make_targets(const Vec3& root, const Mat3& frame, const Vec3& tip) {
  ChainTargets t;
  t.root = root;
  t.frame = frame;
  t.tip = tip;
  return t;
}

void expect_pose_invariants(const Chain& chain, const ChainTargets& targets,
                            const ChainResult& result, const SolverOptions& options) {
  ASSERT_NE(result.status, SolveStatus::InvalidInput) << chain.name;
  for (std::size_t i = 0; i < chain.joint_count; ++i) {
    ASSERT_TRUE(result.joints[i].allFinite()) << chain.name << " joint " << i;
  }
  EXPECT_LT((result.joints[0] - targets.root).norm(), 1e-12) << chain.name;
  EXPECT_LE(max_length_error(chain, result.joints), kLengthTolerance) << chain.name;
  JointArray<Vec3> dirs;
  ASSERT_TRUE(directions_from_joints(chain, result.joints, dirs));
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 ref = segment_reference(dirs, i, targets.frame);
    EXPECT_LE(constraint_violation(chain, i, dirs[i], ref, targets.frame), kConstraintTolerance)
        << chain.name << " segment " << i;
  }
  const double residual = (result.joints[chain.joint_count - 1] - targets.tip).norm();
  EXPECT_NEAR(result.residual, residual, 1e-9) << chain.name;
  EXPECT_EQ(result.status == SolveStatus::Converged, result.residual <= options.tolerance)
      << chain.name << " residual " << result.residual;
  EXPECT_GE(result.iterations, 0);
  EXPECT_TRUE(std::isfinite(result.solve_us) && result.solve_us >= 0.0);
}

void expect_invalid(const ChainResult& result) {
  EXPECT_EQ(result.status, SolveStatus::InvalidInput);
  for (const Vec3& j : result.joints) EXPECT_TRUE(j.array().isNaN().all());
  EXPECT_TRUE(std::isnan(result.residual));
}

}  // namespace legik::test
