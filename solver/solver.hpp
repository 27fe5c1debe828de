#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "solver/chain.hpp"

namespace legik {

//! Options shared by the iterative solvers.
struct SolverOptions {
  double tolerance = 1e-4;     //!< metres: |tip - target| that counts as converged (0.1 mm)
  int max_iterations = 30;     //!< iteration cap
  bool warm_start = true;      //!< start from the previous frame's pose when no seed is given
  double reseed_distance = 0.05;  //!< metres: re-seed from the rest pose when the warm start drifts
};

//! One IK algorithm instance for one chain. It owns its scratch space and warm-start state, both
//! sized at construction, so solve() allocates nothing. Not thread-safe: one instance per chain.
class Solver {
 public:
  virtual ~Solver() = default;
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  //! Solves one frame. Never throws, never allocates; fills `out` (including solve_us).
  virtual SolveStatus solve(const Chain& chain, const ChainTargets& targets,
                            ChainResult& out) noexcept = 0;
  //! Forgets the warm-start state (e.g. after a seek or a gap).
  virtual void reset() noexcept {}
};

//! "fabrik", "ccd", "analytic", "lsq". Throws std::invalid_argument naming the unknown algorithm.
[[nodiscard]] std::unique_ptr<Solver> make_solver(std::string_view algorithm,
                                                  const SolverOptions& options = {});
//! The names make_solver accepts, in leaderboard order.
[[nodiscard]] const std::vector<std::string_view>& solver_names();

}  // namespace legik
