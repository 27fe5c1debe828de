#pragma once

#include "solver/solve_support.hpp"
#include "solver/solver.hpp"

namespace legik {

//! The frame loop shared by the position-based iterative solvers (fabrik, ccd): input checks,
//! the unreachable shortcut (straight chain toward the target), seeding and warm start, then
//! iterate() until the tolerance, the iteration cap or a stall, keeping the best pose.
class IterativeSolver : public Solver {
 public:
  explicit IterativeSolver(const SolverOptions& options) noexcept : options_(options) {}
  SolveStatus solve(const Chain& chain, const ChainTargets& targets,
                    ChainResult& out) noexcept final;
  void reset() noexcept final { warm_.reset(); }

 protected:
  //! One iteration: moves joints_ and directions_ toward targets.tip. On return every joint is
  //! parent + direction * length and every segment satisfies its constraint.
  virtual void iterate(const Chain& chain, const ChainTargets& targets) noexcept = 0;

  JointArray<Vec3> joints_{};
  JointArray<Vec3> directions_{};

 private:
  //! Runs iterate() from the current pose; returns the best residual and the iteration count.
  double iterate_to_target(const Chain& chain, const ChainTargets& targets,
                           int& iterations) noexcept;

  SolverOptions options_;
  WarmStart warm_;
  JointArray<Vec3> best_joints_{};
  JointArray<Vec3> best_directions_{};
};

}  // namespace legik
