// Algorithm-specific behaviour beyond the typed conformance suite.
#include <cmath>
#include <limits>
#include <string_view>

#include <gtest/gtest.h>

#include "solver/forward_kinematics.hpp"
#include "solver/solver.hpp"
#include "tests/solver/conformance_support.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

using test::make_targets;

TEST(WarmStart, AJumpBeyondTheReseedDistanceStartsFromTheRestPose) {
  const Chain chain = test::thesis_chain(false);
  for (std::string_view name : {"fabrik", "ccd", "analytic"}) {
    auto warm = make_solver(name);
    ChainResult r;
    warm->solve(chain, make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3(0.3, 0.4, 0.3)), r);
    ASSERT_EQ(r.status, SolveStatus::Converged) << name;
    // 30 cm away: the warm pose's tip misses by more than reseed_distance (5 cm).
    const ChainTargets jump = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3(-0.2, 0.2, 0.25));
    ChainResult from_warm;
    ChainResult from_fresh;
    warm->solve(chain, jump, from_warm);
    make_solver(name)->solve(chain, jump, from_fresh);
    for (std::size_t i = 0; i < chain.joint_count; ++i) {
      EXPECT_EQ(from_warm.joints[i], from_fresh.joints[i]) << name << " joint " << i;
    }
  }
}

TEST(Lsq, MissingTipIsSolvedFromTheVisibleMarkers) {
  const Chain chain = test::thesis_chain(false);
  JointArray<Vec2> swings;
  swings.fill(Vec2::Zero());
  swings[0] = Vec2(0.05, 0.3);
  swings[1] = Vec2(0.0, -0.6);
  swings[2] = Vec2(0.0, 1.5);
  ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3::Zero());
  forward_kinematics(chain, t.root, t.frame, swings, t.observed);
  t.tip = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  t.weight = {0.0, 1.0, 1.0, 1.0};
  auto solver = make_solver("lsq");
  ChainResult r;
  EXPECT_EQ(solver->solve(chain, t, r), SolveStatus::Degraded);
  EXPECT_TRUE(std::isnan(r.residual));
  EXPECT_LE(max_length_error(chain, r.joints), test::kLengthTolerance);
  for (std::size_t j = 1; j < 4; ++j) EXPECT_LT((r.joints[j] - t.observed[j]).norm(), 1e-4) << j;
  // Nothing visible and no tip: nothing to solve from.
  t.weight.fill(0.0);
  EXPECT_EQ(solver->solve(chain, t, r), SolveStatus::InvalidInput);
  test::expect_invalid(r);
}

TEST(Lsq, ObservedMarkersPickTheRedundantPose) {
  // The thesis chain is redundant for a toe target alone; visible knee and heel decide the pose.
  const Chain chain = test::thesis_chain(false);
  JointArray<Vec2> swings;
  swings.fill(Vec2::Zero());
  swings[0] = Vec2(-0.1, 0.5);
  swings[1] = Vec2(0.0, -0.9);
  swings[2] = Vec2(0.1, 1.4);
  ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3::Zero());
  forward_kinematics(chain, t.root, t.frame, swings, t.observed);
  t.tip = t.observed[3];
  t.weight = {0.0, 1.0, 1.0, 0.0};
  ChainResult r;
  make_solver("lsq")->solve(chain, t, r);
  EXPECT_EQ(r.status, SolveStatus::Converged);
  EXPECT_LT((r.joints[1] - t.observed[1]).norm(), 1e-4);
  EXPECT_LT((r.joints[2] - t.observed[2]).norm(), 1e-4);
}

TEST(Factory, UnknownNameIsRejectedWithTheKnownOnes) {
  try {
    (void)make_solver("jacobian");
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'jacobian'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("fabrik, analytic, ccd, lsq"), std::string::npos);
  }
}

}  // namespace
}  // namespace legik
