// The per-frame solve of every algorithm allocates nothing: a counting global operator new, and
// Eigen's runtime malloc check (EIGEN_RUNTIME_NO_MALLOC with asserts on: an Eigen heap
// allocation aborts the test).
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "solver/forward_kinematics.hpp"
#include "solver/solver.hpp"
#include "tests/support/alloc_guard.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

int* volatile g_sink = nullptr;  // a store the compiler cannot elide

TEST(AllocGuard, CountsAllocations) {
  std::size_t n = 0;
  {
    const test::AllocGuard guard;
    g_sink = new int(3);
    n = guard.count();
  }
  delete g_sink;
  EXPECT_EQ(n, 1U);
}

TEST(AllocGuard, EigenHeapAllocationAborts) {
  EXPECT_DEATH(
      {
        const test::AllocGuard guard;
        Eigen::VectorXd v(64);
        v.setOnes();
        g_sink = reinterpret_cast<int*>(v.data());
      },
      "");
}

TEST(NoAlloc, EverySolverFrameLoopAllocatesNothing) {
  const Chain chains[] = {test::thesis_chain(false), test::thesis_chain(true),
                          test::hip_knee_ankle_chain(false), test::hip_knee_ankle_chain(true)};
  for (std::string_view algorithm : solver_names()) {
    for (const Chain& chain : chains) {
      auto solver = make_solver(algorithm);
      std::mt19937_64 rng(3);
      ChainTargets t;
      t.root = Vec3(0, 0, 1);
      ChainResult r;
      JointArray<Vec3> truth;
      forward_kinematics(chain, t.root, t.frame, test::random_swings(chain, rng), truth);
      t.tip = truth[chain.joint_count - 1];
      solver->solve(chain, t, r);  // warm-up frame
      std::size_t count = 0;
      {
        const test::AllocGuard guard;
        for (int k = 0; k < 100; ++k) {
          forward_kinematics(chain, t.root, t.frame, test::random_swings(chain, rng), truth);
          t.tip = truth[chain.joint_count - 1];
          t.has_seed = k % 3 == 0;
          t.seed = truth;
          t.observed = truth;
          t.weight.fill(k % 2 == 0 ? 1.0 : 0.0);
          solver->solve(chain, t, r);
        }
        t.tip = Vec3(0, 0, 5);  // unreachable
        solver->solve(chain, t, r);
        t.tip.x() = std::numeric_limits<double>::quiet_NaN();
        solver->solve(chain, t, r);
        solver->reset();
        count = guard.count();
      }
      EXPECT_EQ(count, 0U) << algorithm << " on " << chain.name;
    }
  }
}

}  // namespace
}  // namespace legik
