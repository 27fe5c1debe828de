#include "solver/iterative_solver.hpp"

#include <cmath>
#include <limits>

#include "solver/forward_kinematics.hpp"

namespace legik {

SolveStatus IterativeSolver::solve(const Chain& chain, const ChainTargets& targets,
                                   ChainResult& out) noexcept {
  const Stopwatch clock;
  if (!inputs_valid(chain, targets)) return fail_invalid(out, clock);
  const double distance = (targets.tip - targets.root).norm();
  int iterations = 0;
  double residual = 0.0;
  if (distance >= chain.reach()) {
    residual = solve_straight(chain, targets, best_directions_, best_joints_);
  } else {
    const SeedSource source = initial_directions(chain, targets, options_, warm_, directions_);
    best_residual_ = std::numeric_limits<double>::infinity();
    bool stalled = run_from_directions(chain, targets, iterations);
    // Constrained chains can deadlock (a fixed point away from the target): restart from the
    // straight pose toward the target, then from the rest pose, sharing the iteration cap.
    if (stalled && best_residual_ > options_.tolerance) {
      straight_toward(chain, targets, directions_);
      stalled = run_from_directions(chain, targets, iterations);
    }
    if (stalled && best_residual_ > options_.tolerance && source != SeedSource::Rest) {
      rest_directions(chain, targets.frame, directions_);
      run_from_directions(chain, targets, iterations);
    }
    residual = best_residual_;
  }
  const bool converged = residual <= options_.tolerance;
  warm_.store(chain, targets.frame, best_directions_, converged);
  return finish(chain, best_joints_, converged ? SolveStatus::Converged : SolveStatus::Degraded,
                iterations, residual, clock, out);
}

bool IterativeSolver::run_from_directions(const Chain& chain, const ChainTargets& targets,
                                          int& iterations) noexcept {
  const std::size_t tip = chain.joint_count - 1;
  constrain_all(chain, targets.frame, directions_);
  place_joints(chain, targets.root, directions_, joints_);
  double previous = (joints_[tip] - targets.tip).norm();
  keep_if_best(previous);
  int stalled = 0;
  while (best_residual_ > options_.tolerance && iterations < options_.max_iterations) {
    iterate(chain, targets);
    ++iterations;
    const double residual = (joints_[tip] - targets.tip).norm();
    keep_if_best(residual);
    // A stall is a pose that stops moving the tip (with constraints the residual is not
    // monotonic, so progress is judged against the previous iteration, not the best one).
    stalled = std::abs(previous - residual) < options_.stall_improvement ? stalled + 1 : 0;
    previous = residual;
    if (stalled >= options_.stall_iterations) return true;
  }
  return false;
}

void IterativeSolver::keep_if_best(double residual) noexcept {
  if (residual >= best_residual_) return;
  best_residual_ = residual;
  best_joints_ = joints_;
  best_directions_ = directions_;
}

}  // namespace legik
