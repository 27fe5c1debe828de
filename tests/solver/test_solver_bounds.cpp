// Bounded work (issue 13): every iterative solver (fabrik, ccd, lsq) ends an unreachable
// constrained target within a few iterations with the best feasible pose, and returns its best
// pose, reported Degraded, when SolverOptions::deadline_us passes in the middle of a solve.
#include <array>
#include <string_view>

#include <gtest/gtest.h>

#include "solver/forward_kinematics.hpp"
#include "solver/leg_model.hpp"
#include "solver/solve_support.hpp"
#include "solver/solver.hpp"
#include "tests/solver/conformance_support.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

using test::make_targets;

constexpr std::array<std::string_view, 3> kIterative{"fabrik", "ccd", "lsq"};

//! The thesis's constrained chain as the thesis model builds it (thesis_leg.cpp): waist -> knee
//! -> heel -> toe with the thesis lengths, Table 2 limits (10-degree cones at the waist and the
//! heel, a fixed toe), the knee a hinge.
Chain table2_chain() {
  Chain c;
  c.name = "table2";
  c.joint_count = 4;
  c.lengths = {0.54, 0.477, 0.241};
  const std::vector<JointLimit> limits = thesis_table2_limits(4);
  for (std::size_t j = 0; j < 4; ++j) c.limits[j] = limits[j];
  c.kinds[1] = JointKind::Hinge;
  c.validate();
  return c;
}

//! A target the constrained test chain reaches inside its limits, far from its rest pose: hip
//! swung 35 degrees forward and 10 to the right, knee flexed 45, foot 80 degrees up from the shank.
ChainTargets reachable_far_target(const Chain& chain) {
  JointArray<Vec2> swings{};
  swings[0] = Vec2(0.17, 0.61);
  swings[1] = Vec2(0.0, -0.79);
  swings[2] = Vec2(0.0, 1.40);
  JointArray<Vec3> joints;
  forward_kinematics(chain, Vec3(0, 0, 1), Mat3::Identity(), swings, joints);
  return make_targets(Vec3(0, 0, 1), Mat3::Identity(), joints[chain.joint_count - 1]);
}

//! Bound on the iterations of an unreachable constrained solve: well under the cap of 30.
constexpr int kUnreachableIterations = 12;

TEST(SolverBounds, UnreachableConstrainedTargetEndsEarlyWithTheBestFeasiblePose) {
  const Chain chain = table2_chain();
  const SolverOptions options;
  // Within reach of the chain but not of its limits: the toe far forward and to the side of the
  // waist needs a hip swing of about 45 degrees, the waist cone allows 10.
  const std::array<Vec3, 3> tips{Vec3(0.2, 0.55, 0.35), Vec3(-0.3, 0.45, 0.4), Vec3(0.0, 0.7, 0.6)};
  for (std::string_view name : kIterative) {
    for (const Vec3& tip : tips) {
      const ChainTargets targets = make_targets(Vec3(0, 0, 1), Mat3::Identity(), tip);
      ASSERT_LT((tip - targets.root).norm(), chain.reach());
      auto solver = make_solver(name, options);
      ChainResult r;
      solver->solve(chain, targets, r);
      SCOPED_TRACE(std::string(name));
      EXPECT_EQ(r.status, SolveStatus::Degraded);
      EXPECT_GT(r.residual, 0.05);  // genuinely out of the limits' reach
      EXPECT_LE(r.iterations, kUnreachableIterations);
      // Lengths exact, every limit kept, residual consistent.
      EXPECT_LE(max_length_error(chain, r.joints), 1e-12);
      test::expect_pose_invariants(chain, targets, r, options);
      // The best feasible pose: no worse than the straight chain toward the target, constrained.
      JointArray<Vec3> dirs, joints;
      EXPECT_LE(r.residual, solve_straight(chain, targets, dirs, joints) + 1e-12);
    }
  }
}

TEST(SolverBounds, ADeadlineThatPassesMidSolveReturnsTheBestPoseDegraded) {
  for (const bool constrained : {false, true}) {
    const Chain chain = test::thesis_chain(constrained);
    // A target far from the rest pose: without a deadline every solver needs several iterations.
    const ChainTargets targets = reachable_far_target(chain);
    for (std::string_view name : kIterative) {
      SCOPED_TRACE(std::string(name) + (constrained ? " constrained" : " free"));
      SolverOptions free_options;
      free_options.warm_start = false;
      ChainResult unbounded;
      make_solver(name, free_options)->solve(chain, targets, unbounded);
      ASSERT_EQ(unbounded.status, SolveStatus::Converged);
      ASSERT_GE(unbounded.iterations, 2);
      // A deadline of one nanosecond has passed by the end of the first iteration.
      SolverOptions options = free_options;
      options.deadline_us = 1e-3;
      ChainResult r;
      make_solver(name, options)->solve(chain, targets, r);
      EXPECT_EQ(r.status, SolveStatus::Degraded);
      EXPECT_EQ(r.iterations, 1);
      EXPECT_GT(r.residual, unbounded.residual);
      test::expect_pose_invariants(chain, targets, r, options);
      // The pose returned is the best one seen: no worse than where the solve started.
      JointArray<Vec3> rest, start;
      rest_directions(chain, targets.frame, rest);
      constrain_all(chain, targets.frame, rest);
      place_joints(chain, targets.root, rest, start);
      EXPECT_LE(r.residual, (start[chain.joint_count - 1] - targets.tip).norm() + 1e-12);
    }
  }
}

TEST(SolverBounds, NoDeadlineByDefault) {
  EXPECT_EQ(SolverOptions{}.deadline_us, 0.0);
  const Chain chain = test::thesis_chain(true);
  const ChainTargets targets = reachable_far_target(chain);
  for (std::string_view name : kIterative) {
    ChainResult r;
    make_solver(name)->solve(chain, targets, r);
    EXPECT_EQ(r.status, SolveStatus::Converged) << name;
  }
}

}  // namespace
}  // namespace legik
