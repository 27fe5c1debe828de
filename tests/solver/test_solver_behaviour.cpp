// Algorithm-specific behaviour beyond the typed conformance suite.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "solver/forward_kinematics.hpp"
#include "solver/solve_support.hpp"
#include "solver/solver.hpp"
#include "tests/bench/gait.hpp"
#include "tests/solver/conformance_support.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

using test::make_targets;

TEST(Stopwatch, MeasuresTheSameDurationAsTheSteadyClock) {
  // solve_us comes from the TSC where it is invariant: its rate, measured at start-up, must turn
  // ticks into the steady clock's microseconds. Each end of the stopwatch's interval is bracketed
  // by two steady-clock reads, so a preemption between reads widens the bounds instead of failing.
  using Clock = std::chrono::steady_clock;
  const auto us_between = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::micro>(b - a).count();
  };
  for (const auto wait : {std::chrono::milliseconds(5), std::chrono::milliseconds(30)}) {
    const auto s0 = Clock::now();
    const Stopwatch watch;
    const auto s1 = Clock::now();
    std::this_thread::sleep_for(wait);
    const auto s2 = Clock::now();
    const double us = watch.elapsed_us();
    const auto s3 = Clock::now();
    const std::string clock = tick_rate().tsc ? "TSC" : "steady_clock";
    EXPECT_GE(us, 0.99 * us_between(s1, s2) - 1.0) << clock;
    EXPECT_LE(us, 1.01 * us_between(s0, s3) + 1.0) << clock;
  }
  EXPECT_GT(tick_rate().us_per_tick, 0.0);
}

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

// The iterative solvers on bench_solvers' workload (tests/bench/gait.cpp: 1200 frames at 120 Hz,
// both legs, knee 5..60 degrees, so the stance leg is within 0.1 % of full reach). Iteration
// counts are deterministic, so the "FABRIK median iterations <= 3 at 0.1 mm on gait" is
// asserted here; the times are bench_solvers' job.
struct GaitRun {
  int median = 0;
  int p99 = 0;
  int not_converged = 0;
};

GaitRun run_gait(std::string_view algorithm, const Chain& chain, const SolverOptions& options) {
  const bench::Gait gait = bench::make_gait(chain, 1200);
  std::array<std::unique_ptr<Solver>, 2> solvers{make_solver(algorithm, options),
                                                 make_solver(algorithm, options)};
  std::vector<int> iterations;
  GaitRun run;
  for (const auto& frame : gait.frames) {
    for (std::size_t leg = 0; leg < 2; ++leg) {
      ChainResult r;
      solvers[leg]->solve(chain, frame[leg], r);
      test::expect_pose_invariants(chain, frame[leg], r, options);
      iterations.push_back(r.iterations);
      run.not_converged += r.status == SolveStatus::Converged ? 0 : 1;
    }
  }
  std::sort(iterations.begin(), iterations.end());
  run.median = iterations[iterations.size() / 2];
  run.p99 = iterations[iterations.size() * 99 / 100];
  return run;
}

const std::array<Chain, 4>& gait_chains() {
  static const std::array<Chain, 4> chains{test::thesis_chain(false),
                                           test::hip_knee_ankle_chain(false),
                                           test::thesis_chain(true),
                                           test::hip_knee_ankle_chain(true)};
  return chains;
}

TEST(GaitWorkload, FabrikConvergesEveryFrameInAtMostThreeIterationsMedian) {
  for (const Chain& chain : gait_chains()) {
    const GaitRun run = run_gait("fabrik", chain, SolverOptions{});
    EXPECT_LE(run.median, 3) << chain.name;
    EXPECT_LE(run.p99, 5) << chain.name;
    EXPECT_EQ(run.not_converged, 0) << chain.name;
  }
}

TEST(GaitWorkload, CcdConvergesEveryFrame) {
  for (const Chain& chain : gait_chains()) {
    const GaitRun run = run_gait("ccd", chain, SolverOptions{});
    EXPECT_LE(run.median, 3) << chain.name;
    EXPECT_LE(run.p99, 10) << chain.name;
    EXPECT_EQ(run.not_converged, 0) << chain.name;
  }
}

TEST(GaitWorkload, WithoutAccelerationTheNearlyStraightLegStallsAtTheCap) {
  // Two-bone FABRIK and CCD converge by about cos^2(knee flexion) per iteration; at the stance
  // leg's 5-10 degrees the 30-iteration cap is not enough from a seed 0.2 mm off. This is what
  // SolverOptions::accelerate is for; the test shows the option is what makes the difference.
  SolverOptions plain;
  plain.accelerate = false;
  for (std::string_view algorithm : {"fabrik", "ccd"}) {
    const Chain chain = test::hip_knee_ankle_chain(false);
    const GaitRun without = run_gait(algorithm, chain, plain);
    const GaitRun with = run_gait(algorithm, chain, SolverOptions{});
    EXPECT_GT(without.not_converged, 0) << algorithm;
    EXPECT_EQ(without.p99, plain.max_iterations) << algorithm;
    EXPECT_LT(with.p99, without.p99) << algorithm;
  }
}

TEST(WarmStart, AConstantRateKneeFlexionIsPredicted) {
  // The knee flexes at a constant 0.5 degrees per frame from 8 degrees with the hip still. The
  // reach changes by more than twice the 0.1 mm tolerance every frame, so the previous pose
  // (itself within 0.1 mm), even re-aimed at the new target, is never within tolerance; the
  // constant angular-velocity prediction from the last two poses often is (no iteration at all),
  // and never needs more than a few. (Not on every frame: a prediction kept without iterating
  // carries its own error into the next one.)
  const Chain chain = test::hip_knee_ankle_chain(false);
  constexpr int kFrames = 40;
  for (std::string_view algorithm : {"fabrik", "ccd"}) {
    auto solver = make_solver(algorithm);
    JointArray<Vec2> swings;
    swings.fill(Vec2::Zero());
    double previous_reach = 0.0;
    int without_iterating = 0;
    for (int k = 0; k < kFrames; ++k) {
      swings[0] = Vec2(0.0, 0.1);
      swings[1] = Vec2(0.0, -(8.0 + 0.5 * k) * std::numbers::pi / 180.0);
      JointArray<Vec3> truth;
      forward_kinematics(chain, Vec3(0, 0, 1), Mat3::Identity(), swings, truth);
      const double reach = (truth[2] - truth[0]).norm();
      if (k > 0) {
        ASSERT_GT(previous_reach - reach, 2.0 * SolverOptions{}.tolerance);
      }
      previous_reach = reach;
      ChainResult r;
      solver->solve(chain, make_targets(Vec3(0, 0, 1), Mat3::Identity(), truth[2]), r);
      EXPECT_EQ(r.status, SolveStatus::Converged) << algorithm << " frame " << k;
      if (k >= 3) {
        EXPECT_LE(r.iterations, 3) << algorithm << " frame " << k;
        without_iterating += r.iterations == 0 ? 1 : 0;
      }
    }
    EXPECT_GE(without_iterating, (kFrames - 3) / 3) << algorithm;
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
