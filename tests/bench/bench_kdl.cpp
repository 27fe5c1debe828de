// Peer: orocos KDL's ChainIkSolverPos_LMA on the same chains and gait as bench_solvers
// (position-only weights L = (1,1,1,0,0,0), tolerance eps = our 0.1 mm, warm start from the
// previous frame). Ball joints are RotZ-RotX-RotY, a Hinge is RotX (the frame's lateral axis).
#include <chrono>
#include <cmath>
#include <string>

#include <benchmark/benchmark.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>

#include "tests/bench/gait.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

constexpr int kGaitFrames = 1200;

KDL::Chain to_kdl(const Chain& c) {
  KDL::Chain k;
  for (std::size_t i = 0; i + 1 < c.joint_count; ++i) {
    const KDL::Frame bone(KDL::Vector(0.0, 0.0, -c.lengths[i]));
    if (c.kinds[i] == JointKind::Hinge) {
      k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotX), bone));
    } else {
      k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ)));
      k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotX)));
      k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotY), bone));
    }
  }
  return k;
}

void bench_kdl_lma(benchmark::State& state, Chain chain) {
  const bench::Gait gait = bench::make_gait(chain, kGaitFrames);
  const KDL::Chain kdl = to_kdl(chain);
  Eigen::Matrix<double, 6, 1> weights;
  weights << 1, 1, 1, 0, 0, 0;
  KDL::ChainIkSolverPos_LMA ik(kdl, weights, 1e-4, 500, 1e-15);
  KDL::ChainFkSolverPos_recursive fk(kdl);
  const unsigned n = kdl.getNrOfJoints();
  std::array<KDL::JntArray, 2> q{KDL::JntArray(n), KDL::JntArray(n)};
  for (auto& a : q) {
    for (unsigned j = 0; j < n; ++j) a(j) = 0.1;  // off the straight singular pose
  }
  KDL::JntArray out(n);
  bench::FrameStats stats;
  stats.frame_us.reserve(1 << 20);
  std::size_t f = 0;
  int failures = 0;
  for (auto _ : state) {
    const auto& frame = gait.frames[f];
    const auto start = std::chrono::steady_clock::now();
    for (int leg = 0; leg < 2; ++leg) {
      const Vec3 goal = frame[leg].tip - frame[leg].root;
      const KDL::Frame target(KDL::Vector(goal.x(), goal.y(), goal.z()));
      failures += ik.CartToJnt(q[leg], target, out) < 0 ? 1 : 0;
      q[leg] = out;
    }
    const auto stop = std::chrono::steady_clock::now();
    stats.frame_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    for (int leg = 0; leg < 2; ++leg) {  // error outside the timed region
      KDL::Frame tip;
      fk.JntToCart(q[leg], tip);
      const Vec3 goal = frame[leg].tip - frame[leg].root;
      const double e = (Vec3(tip.p.x(), tip.p.y(), tip.p.z()) - goal).norm();
      stats.max_residual = std::max(stats.max_residual, e);
      stats.sum_residual += e;
      stats.converged += e <= 1e-4 ? 1 : 0;
      ++stats.solves;
    }
    f = (f + 1) % gait.frames.size();
  }
  state.counters["p50_us"] = bench::percentile(stats.frame_us, 0.5);
  state.counters["p99_us"] = bench::percentile(stats.frame_us, 0.99);
  state.counters["max_us"] = bench::percentile(stats.frame_us, 1.0);
  state.counters["res_mean_mm"] = 1e3 * stats.sum_residual / stats.solves;
  state.counters["res_max_mm"] = 1e3 * stats.max_residual;
  state.counters["within_0.1mm"] = static_cast<double>(stats.converged) / stats.solves;
  state.counters["failures"] = failures;
}

}  // namespace
}  // namespace legik

int main(int argc, char** argv) {
  using legik::test::hip_knee_ankle_chain;
  using legik::test::thesis_chain;
  for (const legik::Chain& chain : {thesis_chain(false), hip_knee_ankle_chain(false),
                                    hip_knee_ankle_chain(true)}) {
    const std::string label = "kdl_lma/" + chain.name + (chain.name == "hka_constrained" ? "(hinge only)" : "");
    benchmark::RegisterBenchmark(label.c_str(), legik::bench_kdl_lma, chain)
        ->Iterations(12000)
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
