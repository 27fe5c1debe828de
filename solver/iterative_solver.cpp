#include "solver/iterative_solver.hpp"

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
    straight_toward(chain, targets, best_directions_);
    constrain_all(chain, targets.frame, best_directions_);
    place_joints(chain, targets.root, best_directions_, best_joints_);
    residual = (best_joints_[chain.joint_count - 1] - targets.tip).norm();
  } else {
    initial_directions(chain, targets, options_, warm_, directions_);
    constrain_all(chain, targets.frame, directions_);
    place_joints(chain, targets.root, directions_, joints_);
    residual = iterate_to_target(chain, targets, iterations);
  }
  const bool converged = residual <= options_.tolerance;
  warm_.store(chain, targets.frame, best_directions_, converged);
  return finish(chain, best_joints_, converged ? SolveStatus::Converged : SolveStatus::Degraded,
                iterations, residual, clock, out);
}

double IterativeSolver::iterate_to_target(const Chain& chain, const ChainTargets& targets,
                                          int& iterations) noexcept {
  const std::size_t tip = chain.joint_count - 1;
  best_joints_ = joints_;
  best_directions_ = directions_;
  double best = (joints_[tip] - targets.tip).norm();
  int stalled = 0;
  while (best > options_.tolerance && iterations < options_.max_iterations) {
    iterate(chain, targets);
    ++iterations;
    const double residual = (joints_[tip] - targets.tip).norm();
    const bool progressed = residual < best - options_.stall_improvement;
    if (residual < best) {
      best = residual;
      best_joints_ = joints_;
      best_directions_ = directions_;
    }
    stalled = progressed ? 0 : stalled + 1;
    if (stalled >= options_.stall_iterations) break;
  }
  return best;
}

}  // namespace legik
