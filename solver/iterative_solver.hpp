#pragma once

#include "solver/solve_support.hpp"
#include "solver/solver.hpp"

namespace legik {

//! The frame loop shared by the position-based iterative solvers (fabrik, ccd): input checks,
//! the unreachable shortcut (straight chain toward the target), seeding and warm start, then
//! iterate() until the tolerance, the iteration cap or a stall, keeping the best pose. A stall
//! above tolerance restarts from the straight pose toward the target, then from the rest pose.
//! Between iterations the pose may be extrapolated along the iteration's own steps
//! (SolverOptions::accelerate); every iteration is still one iterate() call.
class IterativeSolver : public Solver {
 public:
  explicit IterativeSolver(const SolverOptions& options) noexcept : options_(options) {}
  SolveStatus solve(const Chain& chain, const ChainTargets& targets,
                    ChainResult& out) noexcept final;
  void reset() noexcept final { warm_.reset(); }
  void save_state() noexcept final { saved_warm_ = warm_; }
  void restore_state() noexcept final { warm_ = saved_warm_; }

 protected:
  //! One iteration: moves joints_ and directions_ toward targets.tip. On return every joint is
  //! parent + direction * length and every segment satisfies its constraint.
  virtual void iterate(const Chain& chain, const ChainTargets& targets) noexcept = 0;

  JointArray<Vec3> joints_{};
  JointArray<Vec3> directions_{};

 private:
  //! How run_from_directions ended: tolerance or iteration cap, a stall, the deadline.
  enum class RunEnd { Done, Stalled, OutOfReach, Deadline };
  //! Constrains and places directions_, then runs iterate() until the tolerance, the cap, a
  //! stall or SolverOptions::deadline_us on `clock`; counts into `iterations` and keeps the best
  //! pose. On a constrained chain a run whose best residual stops falling (by 1 % of itself in
  //! stall_iterations iterations) while still 100 tolerances from the target, or, after 6
  //! iterations, falls slowly (by less than 5 % in stall_iterations iterations, 20 tolerances
  //! away; by less than 30 % and 2 tolerances away when its best pose lies on a limit) and at
  //! that rate would not reach the tolerance within the iteration cap, ends OutOfReach: the
  //! target is outside what the limits reach, or the run creeps along a limit (no restart).
  RunEnd run_from_directions(const Chain& chain, const ChainTargets& targets,
                             const Stopwatch& clock, int& iterations) noexcept;
  void keep_if_best(double residual) noexcept;
  //! Some segment of the best pose lies on its limit (a cone's edge or a hinge bound).
  [[nodiscard]] bool best_on_limit(const Chain& chain, const Mat3& frame) const noexcept;
  //! Sequence acceleration of the fixed-point iteration (SolverOptions::accelerate). When this
  //! iteration's joint step (joints_ - before) and the previous one (step_, valid if has_step)
  //! point the same way and shrink by a ratio q < 1, moves every joint q / (1 - q) steps further,
  //! then re-applies the constraints and re-places the joints from the root (lengths exact). Keeps
  //! the result only when it lowers `residual` (updated); true when kept. Always records this
  //! step in step_.
  bool extrapolate(const Chain& chain, const ChainTargets& targets, const JointArray<Vec3>& before,
                   bool has_step, double& residual) noexcept;

  SolverOptions options_;
  WarmStart warm_{WarmStart::Mode::Predicted};
  WarmStart saved_warm_{WarmStart::Mode::Predicted};
  JointArray<Vec3> best_joints_{};
  JointArray<Vec3> best_directions_{};
  double best_residual_ = 0.0;
  bool constrained_ = false;             //!< this solve's chain has an active limit or a hinge
  JointArray<Vec3> step_{};              //!< last iteration's joint step
  JointArray<Vec3> saved_joints_{};      //!< the pose before an extrapolation, to undo it
  JointArray<Vec3> saved_directions_{};
};

}  // namespace legik
