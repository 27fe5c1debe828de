// Per algorithm, both legs per frame on a synthetic gait (tests/bench/gait.hpp): p50/p99/max
// microseconds per frame, median/p99 iterations per leg, residuals.
#include <chrono>
#include <string>

#include <benchmark/benchmark.h>

#include "solver/solver.hpp"
#include "tests/bench/gait.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

constexpr int kGaitFrames = 1200;  // 10 s at 120 Hz

void report(benchmark::State& state, bench::FrameStats& s) {
  std::vector<double> iters(s.iterations.begin(), s.iterations.end());
  state.counters["p50_us"] = bench::percentile(s.frame_us, 0.5);
  state.counters["p99_us"] = bench::percentile(s.frame_us, 0.99);
  state.counters["max_us"] = bench::percentile(s.frame_us, 1.0);
  state.counters["iter_p50"] = bench::percentile(iters, 0.5);
  state.counters["iter_p99"] = bench::percentile(iters, 0.99);
  state.counters["res_mean_mm"] = 1e3 * s.sum_residual / s.solves;
  state.counters["res_max_mm"] = 1e3 * s.max_residual;
  state.counters["converged"] = static_cast<double>(s.converged) / s.solves;
}

void bench_solver(benchmark::State& state, const char* algorithm, Chain chain) {
  const bench::Gait gait = bench::make_gait(chain, kGaitFrames);
  std::array<std::unique_ptr<Solver>, 2> solvers{make_solver(algorithm), make_solver(algorithm)};
  bench::FrameStats stats;
  stats.frame_us.reserve(1 << 20);
  stats.iterations.reserve(1 << 21);
  std::array<ChainResult, 2> results;
  std::size_t f = 0;
  for (auto _ : state) {
    const auto& frame = gait.frames[f];
    const auto start = std::chrono::steady_clock::now();
    solvers[0]->solve(chain, frame[0], results[0]);
    solvers[1]->solve(chain, frame[1], results[1]);
    const auto stop = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(results);
    stats.frame_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    for (const ChainResult& r : results) {
      stats.iterations.push_back(r.iterations);
      stats.max_residual = std::max(stats.max_residual, r.residual);
      stats.sum_residual += r.residual;
      stats.converged += r.status == SolveStatus::Converged ? 1 : 0;
      ++stats.solves;
    }
    f = (f + 1) % gait.frames.size();
  }
  report(state, stats);
}

void register_all() {
  for (std::string_view name : solver_names()) {
    for (const bool constrained : {false, true}) {
      for (const Chain& chain : {test::thesis_chain(constrained), test::hip_knee_ankle_chain(constrained)}) {
        const std::string label = std::string(name) + "/" + chain.name;
        benchmark::RegisterBenchmark(label.c_str(), bench_solver, name.data(), chain)
            ->Iterations(48000)
            ->Unit(benchmark::kMicrosecond);
      }
    }
  }
}

}  // namespace
}  // namespace legik

int main(int argc, char** argv) {
  legik::register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
