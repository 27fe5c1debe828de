#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "solver/chain.hpp"

namespace legik {

//! Options shared by the solvers (each ignores what it does not use).
struct SolverOptions {
  double tolerance = 1e-4;     //!< metres: |tip - target| that counts as converged (0.1 mm)
  int max_iterations = 30;     //!< iteration cap (lsq: Levenberg-Marquardt steps)
  //! Start from the previous frames' poses when no seed is given. fabrik, ccd and lsq extrapolate
  //! the last two converged poses at constant angular velocity and re-aim the result at the new
  //! target (WarmStart::Mode::Predicted); analytic uses the last converged pose as it was.
  bool warm_start = true;
  //! fabrik, ccd: sequence acceleration of the iteration. Near full extension (the stance leg)
  //! both converge linearly with a ratio close to 1 (two-bone FABRIK: about cos^2 of the knee
  //! flexion per iteration), so after two iterations that moved the joints the same way the
  //! remaining geometric series of steps is taken at once, kept only when it lowers the residual.
  bool accelerate = true;
  //! Metres: the warm start is dropped (re-seeded from the rest pose) when the previous pose's tip,
  //! placed from the new root, misses the new target by more than this, or when the previous
  //! solve did not converge.
  double reseed_distance = 0.05;
  //! Metres: an iteration that changes the residual by less than this counts as stalled;
  //! `stall_iterations` stalled iterations in a row end the solve (the best pose is kept).
  double stall_improvement = 1e-7;
  int stall_iterations = 3;
  //! lsq: weight of the tip target against observed points of weight 1 (squared-metre units);
  //! higher values pin the tip harder but slow Levenberg-Marquardt down (ill-conditioning).
  double lsq_tip_weight = 1e2;
  //! lsq: weight per squared radian of a soft joint-limit violation.
  double lsq_limit_weight = 1e2;
  //! lsq: weight per squared radian of a change from the previous solution (temporal prior);
  //! used only when there is no seed term (no seed given, or lsq_seed_weight 0).
  double lsq_prior_weight = 1e-4;
  //! lsq: weight per squared radian of a change from the given seed pose (ChainTargets::seed,
  //! e.g. the pose prior's pose for this frame); 0 = no such term. It replaces the temporal prior,
  //! which pulled the null space of a tip-only solve toward the previous frame (a lag that cost
  //! the prior variant 1-2 cm at the knee, docs/accuracy.md) and, being 1e6 times weaker than the
  //! tip, left Levenberg-Marquardt crawling along a curved valley to its step cap.
  double lsq_seed_weight = 1e-1;
  //! lsq: start Levenberg-Marquardt from FABRIK's solve of the tip target from the same start pose
  //! (when the tip target is given), so that it only has to refine.
  bool lsq_fabrik_start = true;
  //! fabrik, ccd, lsq: wall-time budget of one solve in microseconds, from its start; when it
  //! passes the solve returns its best pose so far (Degraded unless within tolerance). 0 = none
  //! (offline). legikd derives it from budget_us.
  double deadline_us = 0.0;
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
  //! Keeps a copy of the state that carries from one solve to the next (warm start, temporal
  //! prior), which restore_state() puts back: solves between the two leave no trace. Used to run
  //! a frame's code and data through the caches before the frame is due (LegTracker::warm).
  virtual void save_state() noexcept {}
  virtual void restore_state() noexcept {}
};

//! "fabrik", "ccd", "analytic", "lsq". Throws std::invalid_argument naming the unknown algorithm.
[[nodiscard]] std::unique_ptr<Solver> make_solver(std::string_view algorithm,
                                                  const SolverOptions& options = {});
//! The names make_solver accepts, in leaderboard order.
[[nodiscard]] const std::vector<std::string_view>& solver_names();

}  // namespace legik
