// Solves bench_solvers' gait (tests/bench/gait.cpp) twice with one algorithm on one chain and
// prints the iteration histogram; a fixed workload to count instructions with callgrind:
//   valgrind --tool=callgrind --toggle-collect='legik::IterativeSolver::solve*'
//     build/release/tests/bench/gait_solves fabrik hka   (one command line)
// (legik::AnalyticSolver::solve* for analytic), total / 4800 = instructions per leg solve.
// Usage: gait_solves ALGORITHM thesis|hka [constrained]
#include <cstdio>
#include <map>
#include <memory>
#include <string_view>

#include "solver/solver.hpp"
#include "tests/bench/gait.hpp"
#include "tests/support/test_chains.hpp"

int main(int argc, char** argv) {
  using namespace legik;
  if (argc < 3) {
    std::fprintf(stderr, "usage: gait_solves ALGORITHM thesis|hka [constrained]\n");
    return 2;
  }
  const bool constrained = argc > 3 && std::string_view(argv[3]) == "constrained";
  const Chain chain = std::string_view(argv[2]) == "hka" ? test::hip_knee_ankle_chain(constrained)
                                                          : test::thesis_chain(constrained);
  const bench::Gait gait = bench::make_gait(chain, 1200);
  std::unique_ptr<Solver> solvers[2] = {make_solver(argv[1]), make_solver(argv[1])};
  std::map<int, int> histogram;
  int not_converged = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& frame : gait.frames) {
      for (std::size_t leg = 0; leg < 2; ++leg) {
        ChainResult r;
        solvers[leg]->solve(chain, frame[leg], r);
        ++histogram[r.iterations];
        not_converged += r.status == SolveStatus::Converged ? 0 : 1;
      }
    }
  }
  std::printf("%s/%s: iterations:count", argv[1], chain.name.c_str());
  for (const auto& [iterations, count] : histogram) std::printf(" %d:%d", iterations, count);
  std::printf("; not converged %d of %zu\n", not_converged, 4 * gait.frames.size());
  return 0;
}
