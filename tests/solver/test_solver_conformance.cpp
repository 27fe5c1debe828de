// One typed suite run by every IK algorithm (make_solver by name).
#include <cmath>
#include <numbers>
#include <random>
#include <string_view>

#include <gtest/gtest.h>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"
#include "solver/solve_support.hpp"
#include "solver/solver.hpp"
#include "tests/solver/conformance_support.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

using test::expect_invalid;
using test::expect_pose_invariants;
using test::make_targets;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Per algorithm: the fraction of random reachable targets (cold start, 500-iteration cap) it must
// solve to 0.1 mm, free and constrained (the lowest of the thesis and hip-knee-ankle chains;
// measured: fabrik 0.994 / 0.978, ccd 0.99 / 0.75, analytic 1.0 / 0.52 (its 4-joint tail is
// rigid), lsq 0.90 / 0.86 (100 steps), at the default count; the floors leave room for the
// sampling spread of smaller LEGIK_PROPERTY_COUNT values (fabrik 0.98 on the first 200)).
// Fabrik's constrained floor is 0.94 since issue 13's bounded work: a run whose best pose lies on
// a limit and whose best residual, 0.2-2 mm off, stalls for stall_iterations iterations now ends
// (Degraded) instead of waiting for a late jump; on the real trials such runs crept along the
// limit to the cap. Measured on the thesis chain: 0.9507 before, 0.942 after (ccd 0.935 and lsq
// 0.948 / 0.939 stay above their floors).
struct Fabrik {
  static constexpr std::string_view kName = "fabrik";
  static constexpr double kFree = 0.97, kConstrained = 0.94;
  static constexpr int kMaxIterations = 500;
};
struct Ccd {
  static constexpr std::string_view kName = "ccd";
  static constexpr double kFree = 0.97, kConstrained = 0.72;
  static constexpr int kMaxIterations = 500;
};
struct Analytic {
  static constexpr std::string_view kName = "analytic";
  static constexpr double kFree = 1.0, kConstrained = 0.5;
  static constexpr int kMaxIterations = 500;
};
struct Lsq {  // local minima from the rest pose on targets far from it
  static constexpr std::string_view kName = "lsq";
  static constexpr double kFree = 0.88, kConstrained = 0.84;
  static constexpr int kMaxIterations = 100;
};

template <typename Algorithm>
class SolverConformance : public ::testing::Test {
 public:
  static SolverOptions options() {
    SolverOptions o;
    o.max_iterations = Algorithm::kMaxIterations;
    return o;
  }
  std::unique_ptr<Solver> fresh() const { return make_solver(Algorithm::kName, options()); }

  //! FK -> IK -> FK on random reachable targets; returns the converged fraction.
  double random_round_trips(const Chain& chain, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> coord(-2.0, 2.0);
    const int count = test::property_count(1500);
    int converged = 0;
    const auto failures = [] {
      return ::testing::UnitTest::GetInstance()->current_test_info()->result()->total_part_count();
    };
    const int failures_before = failures();
    for (int k = 0; k < count; ++k) {
      auto solver = fresh();  // cold start: every target from the rest pose
      const Mat3 frame = test::random_yaw(rng);
      const Vec3 root(coord(rng), coord(rng), coord(rng));
      JointArray<Vec3> truth;
      forward_kinematics(chain, root, frame, test::random_swings(chain, rng), truth);
      const ChainTargets targets = make_targets(root, frame, truth[chain.joint_count - 1]);
      ChainResult r;
      solver->solve(chain, targets, r);
      expect_pose_invariants(chain, targets, r, options());
      // FK of the solved angles reproduces the solved joints.
      JointArray<Vec3> dirs;
      JointArray<Vec2> swings;
      JointArray<Vec3> again;
      EXPECT_TRUE(directions_from_joints(chain, r.joints, dirs));
      swings_from_directions(chain, frame, dirs, swings);
      forward_kinematics(chain, root, frame, swings, again);
      for (std::size_t i = 0; i < chain.joint_count; ++i) {
        EXPECT_LT((again[i] - r.joints[i]).norm(), 1e-9) << chain.name << " joint " << i;
      }
      if (r.status == SolveStatus::Converged) ++converged;
      if (failures() != failures_before) {
        ADD_FAILURE() << "first failing target " << k << " of chain " << chain.name;
        return 0.0;
      }
    }
    return static_cast<double>(converged) / count;
  }
};

using Algorithms = ::testing::Types<Fabrik, Ccd, Analytic, Lsq>;
class AlgorithmName {
 public:
  template <typename T>
  static std::string GetName(int) {
    return std::string(T::kName);
  }
};
TYPED_TEST_SUITE(SolverConformance, Algorithms, AlgorithmName);

TYPED_TEST(SolverConformance, NameMatches) { EXPECT_EQ(this->fresh()->name(), TypeParam::kName); }

TYPED_TEST(SolverConformance, RandomReachableFree) {
  for (const Chain& chain : {test::thesis_chain(false), test::hip_knee_ankle_chain(false)}) {
    EXPECT_GE(this->random_round_trips(chain, 20261213), TypeParam::kFree) << chain.name;
  }
}

TYPED_TEST(SolverConformance, RandomReachableConstrained) {
  for (const Chain& chain : {test::thesis_chain(true), test::hip_knee_ankle_chain(true)}) {
    EXPECT_GE(this->random_round_trips(chain, 7), TypeParam::kConstrained) << chain.name;
  }
}

// A one-segment chain whose only constraint is the four-angle cone at the root (reference -up).
Chain cone_chain() {
  Chain c;
  c.name = "cone";
  c.joint_count = 2;
  c.lengths = {0.5};
  c.limits[0].active = true;
  c.limits[0].up_deg = 20.0;
  c.limits[0].down_deg = 40.0;
  c.limits[0].left_deg = 60.0;
  c.limits[0].right_deg = 100.0;  // >= 90: the cone opens past the joint's plane
  return c;
}

//! Solves the cone chain for a target at swing `swing_deg` and returns the solved swing (degrees).
template <typename Fixture>
Vec2 solve_cone(Fixture& f, const Vec2& swing_deg, SolveStatus expected) {
  const Chain chain = cone_chain();
  const Mat3 frame(Eigen::AngleAxisd(0.7, Vec3::UnitZ()));
  const Vec3 down = -frame.col(2);
  const SwingBasis basis = swing_basis(down, frame);
  const Vec3 dir = direction_from_swing(swing_deg * kDeg, down, basis);
  const ChainTargets t = make_targets(Vec3(0.1, 0.2, 1.0), frame, Vec3(0.1, 0.2, 1.0) + 0.5 * dir);
  ChainResult r;
  f.fresh()->solve(chain, t, r);
  expect_pose_invariants(chain, t, r, f.options());
  EXPECT_EQ(r.status, expected) << "target swing " << swing_deg.transpose();
  return swing_of((r.joints[1] - r.joints[0]).normalized(), down, basis) / kDeg;
}

TYPED_TEST(SolverConformance, ConeQuadrantsInsideAndOutside) {
  const JointLimit l = cone_chain().limits[0];
  for (const double sx : {1.0, -1.0}) {
    for (const double sy : {1.0, -1.0}) {
      const double a = sx > 0 ? l.right_deg : l.left_deg;
      const double b = sy > 0 ? l.up_deg : l.down_deg;
      const Vec2 inside(sx * 0.6 * a, sy * 0.6 * b);
      EXPECT_LT((solve_cone(*this, inside, SolveStatus::Converged) - inside).norm(), 1e-3);
      const Vec2 out = solve_cone(*this, Vec2(sx * 0.9 * a, sy * 0.9 * b), SolveStatus::Degraded);
      EXPECT_NEAR(std::hypot(out.x() / a, out.y() / b), 1.0, 1e-3) << "on the quadrant's ellipse";
      EXPECT_GT(out.x() * sx, 0.0);
      EXPECT_GT(out.y() * sy, 0.0);
    }
  }
}

TYPED_TEST(SolverConformance, ConeAnglesBeyondNinetyAndBehindTheJoint) {
  EXPECT_LT((solve_cone(*this, Vec2(95, 0), SolveStatus::Converged) - Vec2(95, 0)).norm(), 1e-3);
  EXPECT_LT((solve_cone(*this, Vec2(130, 0), SolveStatus::Degraded) - Vec2(100, 0)).norm(), 1e-3);
  // Behind the joint (swing > 90 degrees into the 40-degree "down" quadrant): onto its boundary.
  EXPECT_LT((solve_cone(*this, Vec2(0, -150), SolveStatus::Degraded) - Vec2(0, -40)).norm(), 1e-3);
  // Straight up, opposite the reference: no azimuth; any point of the cone is acceptable.
  const Vec2 opposite = solve_cone(*this, Vec2(0, 180), SolveStatus::Degraded);
  EXPECT_TRUE(opposite.allFinite());
}

TYPED_TEST(SolverConformance, NearStraightLeg) {
  for (const Chain& chain : {test::hip_knee_ankle_chain(false), test::hip_knee_ankle_chain(true)}) {
    JointArray<Vec2> swings;
    swings.fill(Vec2::Zero());
    swings[0] = Vec2(0.0, 10.0 * kDeg);
    swings[1] = Vec2(0.0, -3.0 * kDeg);  // 3 degrees of knee flexion: 99.9 % of full reach
    JointArray<Vec3> truth;
    forward_kinematics(chain, Vec3(0, 0, 1), Mat3::Identity(), swings, truth);
    const ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), truth[2]);
    ChainResult r;
    this->fresh()->solve(chain, t, r);
    expect_pose_invariants(chain, t, r, this->options());
    EXPECT_LT(r.residual, 1e-3) << chain.name;
  }
}

TYPED_TEST(SolverConformance, TargetAtTheRoot) {
  for (const Chain& chain : {test::thesis_chain(false), test::hip_knee_ankle_chain(false),
                             test::thesis_chain(true), test::hip_knee_ankle_chain(true)}) {
    const ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3(0, 0, 1));
    ChainResult r;
    this->fresh()->solve(chain, t, r);
    expect_pose_invariants(chain, t, r, this->options());
    EXPECT_GE(r.residual, min_reach(chain) - 1e-9) << chain.name;
  }
}

TYPED_TEST(SolverConformance, CollinearPoleFallsBack) {
  for (const Chain& chain : {test::hip_knee_ankle_chain(false), test::hip_knee_ankle_chain(true)}) {
    ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3(0, 0, 0.4));
    t.has_pole = true;
    t.pole = t.tip - t.root;
    ChainResult r;
    this->fresh()->solve(chain, t, r);
    expect_pose_invariants(chain, t, r, this->options());
    EXPECT_EQ(r.status, SolveStatus::Converged) << chain.name;
  }
}

TYPED_TEST(SolverConformance, NonFiniteOrInvalidInputIsRejected) {
  const Chain chain = test::thesis_chain(true);
  const ChainTargets good = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3(0.1, 0.3, 0.2));
  auto solver = this->fresh();
  ChainResult r;
  const auto expect_rejected = [&](const Chain& c, const ChainTargets& t) {
    EXPECT_EQ(solver->solve(c, t, r), SolveStatus::InvalidInput);
    expect_invalid(r);
  };
  ChainTargets t = good;
  t.root.x() = kNaN;
  expect_rejected(chain, t);
  t = good;
  t.tip.z() = kNaN;
  expect_rejected(chain, t);
  t = good;
  t.tip.y() = std::numeric_limits<double>::infinity();
  expect_rejected(chain, t);
  t = good;
  t.frame(1, 1) = kNaN;
  expect_rejected(chain, t);
  t = good;
  t.frame(0, 0) = 2.0;  // not a rotation
  expect_rejected(chain, t);
  Chain bad = chain;
  bad.lengths[1] = 0.0;
  expect_rejected(bad, good);
  bad = chain;
  bad.joint_count = 1;
  expect_rejected(bad, good);
  // The rejected frames left no state behind: the next valid frame solves as on a fresh solver.
  ChainResult fresh_result;
  this->fresh()->solve(chain, good, fresh_result);
  solver->solve(chain, good, r);
  EXPECT_EQ(r.status, fresh_result.status);
  for (std::size_t i = 0; i < chain.joint_count; ++i) EXPECT_EQ(r.joints[i], fresh_result.joints[i]);
}

TYPED_TEST(SolverConformance, IdenticalInputGivesIdenticalOutput) {
  const Chain chain = test::thesis_chain(true);
  auto a = this->fresh();
  auto b = this->fresh();
  std::mt19937_64 rng(99);
  for (int k = 0; k < 50; ++k) {
    JointArray<Vec3> truth;
    forward_kinematics(chain, Vec3(0, 0, 1), Mat3::Identity(), test::random_swings(chain, rng),
                       truth);
    const ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), truth[3]);
    ChainResult ra;
    ChainResult rb;
    a->solve(chain, t, ra);
    b->solve(chain, t, rb);
    ASSERT_EQ(ra.status, rb.status);
    ASSERT_EQ(ra.iterations, rb.iterations);
    ASSERT_EQ(ra.residual, rb.residual);
    for (std::size_t i = 0; i < chain.joint_count; ++i) ASSERT_EQ(ra.joints[i], rb.joints[i]);
  }
  // reset() forgets the warm start: the next solve equals a fresh solver's.
  const ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3(0.2, 0.3, 0.3));
  ChainResult ra;
  ChainResult rf;
  a->reset();
  a->solve(chain, t, ra);
  this->fresh()->solve(chain, t, rf);
  for (std::size_t i = 0; i < chain.joint_count; ++i) EXPECT_EQ(ra.joints[i], rf.joints[i]);
}

TYPED_TEST(SolverConformance, UnreachableGivesStraightChainTowardTarget) {
  for (const Chain& chain : {test::thesis_chain(false), test::hip_knee_ankle_chain(true)}) {
    const Vec3 dir = Vec3(0.1, 0.4, -1.0).normalized();  // inside the hip cone
    const ChainTargets t =
        make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3(0, 0, 1) + 1.5 * chain.reach() * dir);
    ChainResult r;
    this->fresh()->solve(chain, t, r);
    expect_pose_invariants(chain, t, r, this->options());
    EXPECT_EQ(r.status, SolveStatus::Degraded);
    EXPECT_NEAR(r.residual, 0.5 * chain.reach(), 1e-9);
    for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
      EXPECT_LT(((r.joints[i + 1] - r.joints[i]).normalized() - dir).norm(), 1e-9) << chain.name;
    }
  }
}

TYPED_TEST(SolverConformance, SeedIsKeptWhenItAlreadyReaches) {
  const Chain chain = test::thesis_chain(false);
  std::mt19937_64 rng(5);
  for (int k = 0; k < 20; ++k) {
    ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), Vec3::Zero());
    forward_kinematics(chain, t.root, t.frame, test::random_swings(chain, rng), t.seed);
    t.tip = t.seed[3];
    t.has_seed = true;
    ChainResult r;
    this->fresh()->solve(chain, t, r);
    EXPECT_EQ(r.status, SolveStatus::Converged);
    for (std::size_t i = 0; i < 4; ++i) EXPECT_LT((r.joints[i] - t.seed[i]).norm(), 1e-6);
  }
}

TYPED_TEST(SolverConformance, WarmStartFollowsASmoothMotion) {
  const Chain chain = test::thesis_chain(true);
  auto solver = this->fresh();
  JointArray<Vec2> swings;
  swings.fill(Vec2::Zero());
  for (int k = 0; k < 200; ++k) {
    const double phase = 2.0 * std::numbers::pi * k / 100.0;
    swings[0] = Vec2(0.0, 20.0 * kDeg * std::sin(phase));
    swings[1] = Vec2(0.0, -(30.0 + 25.0 * std::cos(phase)) * kDeg);
    swings[2] = Vec2(0.0, (90.0 + 10.0 * std::sin(phase)) * kDeg);
    JointArray<Vec3> truth;
    forward_kinematics(chain, Vec3(0, 0, 1), Mat3::Identity(), swings, truth);
    const ChainTargets t = make_targets(Vec3(0, 0, 1), Mat3::Identity(), truth[3]);
    ChainResult r;
    solver->solve(chain, t, r);
    expect_pose_invariants(chain, t, r, this->options());
    EXPECT_EQ(r.status, SolveStatus::Converged) << "frame " << k;
  }
}

}  // namespace
}  // namespace legik
