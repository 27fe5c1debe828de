#include "solver/iterative_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"

namespace legik {

namespace {

// Extrapolation (IterativeSolver::extrapolate): only when the last two iterations moved the
// joints nearly the same way (cosine above kMinCosine) and the step shrank by a ratio in
// (0, kMaxRatio); at most kMaxAhead last steps ahead.
constexpr double kMinCosine = 0.99;
constexpr double kMaxRatio = 0.999;
constexpr double kMaxAhead = 100.0;
constexpr double kTinyStepSq = 1e-30;  // squared metres
// Constrained chains: a run ends as stalled when its best residual has not fallen by this
// fraction of itself in SolverOptions::stall_iterations iterations.
constexpr double kMinProgress = 0.01;
constexpr double kFarFromTarget = 100.0;  // tolerances
// ... or when it fell by less than (1 - kSlowRate) of itself in those iterations and, at that
// rate, would not reach the tolerance within the iteration cap (it creeps along a limit).
constexpr double kSlowRate = 0.95;
constexpr int kSlowFrom = 6;         // iterations of the solve before the slow-rate rule applies
constexpr double kSlowAbove = 20.0;  // tolerances: closer, a slow run is left to converge ...
// ... unless its best pose lies on a limit (within kOnLimitSlack radians): on the real trials
// such runs crept 2-3 % per iteration at 1-3 mm for the whole cap (issue 13); there the rule
// applies from kSlowOnLimitAbove tolerances and at any rate below kSlowOnLimitRate.
constexpr double kSlowOnLimitAbove = 2.0;
constexpr double kSlowOnLimitRate = 0.7;
constexpr double kOnLimitSlack = 1e-6;
constexpr double kCreepBelow = 5.0;  // tolerances: unconstrained creep (run_from_directions)

}  // namespace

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
    constrained_ = has_constraints(chain);
    RunEnd end = run_from_directions(chain, targets, clock, iterations);
    // Constrained chains can deadlock (a fixed point away from the target): restart from the
    // straight pose toward the target, then from the rest pose, sharing the iteration cap. A run
    // that ended out of reach of the limits is not restarted; the straight pose is compared.
    if (end == RunEnd::Stalled && best_residual_ > options_.tolerance) {
      straight_toward(chain, targets, directions_);
      end = run_from_directions(chain, targets, clock, iterations);
    }
    if (end == RunEnd::Stalled && best_residual_ > options_.tolerance && source != SeedSource::Rest) {
      rest_directions(chain, targets.frame, directions_);
      run_from_directions(chain, targets, clock, iterations);
    }
    if (end == RunEnd::OutOfReach) {
      // Out of the limits' reach, the straight chain toward the target (constrained) can still
      // be closer than where the run ended: placed, not iterated.
      const std::size_t tip = chain.joint_count - 1;
      straight_toward(chain, targets, directions_);
      constrain_all(chain, targets.frame, directions_);
      place_joints(chain, targets.root, directions_, joints_);
      keep_if_best((joints_[tip] - targets.tip).norm());
    }
    residual = best_residual_;
  }
  const bool converged = residual <= options_.tolerance;
  warm_.store(chain, targets.frame, best_directions_, converged);
  return finish(chain, best_joints_, converged ? SolveStatus::Converged : SolveStatus::Degraded,
                iterations, residual, clock, out);
}

IterativeSolver::RunEnd IterativeSolver::run_from_directions(const Chain& chain,
                                                             const ChainTargets& targets,
                                                             const Stopwatch& clock,
                                                             int& iterations) noexcept {
  const std::size_t tip = chain.joint_count - 1;
  constrain_all(chain, targets.frame, directions_);
  place_joints(chain, targets.root, directions_, joints_);
  double previous = (joints_[tip] - targets.tip).norm();
  keep_if_best(previous);
  int stalled = 0;
  bool have_step = false;
  // Constrained chains: the best residual of this run when it last made progress, and the
  // iterations since then.
  double mark = best_residual_;
  int idle = 0;
  double window_start = best_residual_;  // the best residual stall_iterations iterations ago
  int window = 0;
  while (best_residual_ > options_.tolerance && iterations < options_.max_iterations) {
    const JointArray<Vec3> before = joints_;
    iterate(chain, targets);
    ++iterations;
    double residual = (joints_[tip] - targets.tip).norm();
    if (options_.accelerate) {
      // Extrapolate after two iterations that moved the joints the same way; the next
      // extrapolation needs two fresh steps again.
      have_step = !extrapolate(chain, targets, before, have_step, residual);
    }
    keep_if_best(residual);
    if (deadline_passed(options_, clock)) return RunEnd::Deadline;
    // A stall is a pose that stops moving the tip (with constraints the residual is not
    // monotonic, so progress is judged against the previous iteration, not the best one).
    stalled = std::abs(previous - residual) < options_.stall_improvement ? stalled + 1 : 0;
    previous = residual;
    if (stalled >= options_.stall_iterations) return RunEnd::Stalled;
    if (constrained_) {
      // With limits the iteration can circle or creep toward a pose the limits never let reach
      // the target (on the real trials: millimetres from it, along a limit boundary, for the
      // whole cap). Stop when the best residual, still kFarFromTarget tolerances away, has not
      // fallen by kMinProgress of itself for stall_iterations iterations, or when it falls
      // slowly (kSlowRate) and, at the rate it fell over the last stall_iterations iterations,
      // would not reach the tolerance within the iteration cap (the best pose is kept).
      if (best_residual_ < (1.0 - kMinProgress) * mark ||
          best_residual_ < kFarFromTarget * options_.tolerance) {
        mark = best_residual_;
        idle = 0;
      } else if (++idle >= options_.stall_iterations) {
        return RunEnd::OutOfReach;
      }
      if (++window >= options_.stall_iterations) {
        const double rate = best_residual_ / window_start;
        const double windows_left = static_cast<double>(options_.max_iterations - iterations) /
                                    static_cast<double>(window);
        const bool slow =
            iterations >= kSlowFrom &&
            best_residual_ * std::pow(rate, windows_left) > options_.tolerance &&
            ((best_residual_ > kSlowAbove * options_.tolerance && rate > kSlowRate) ||
             (best_residual_ > kSlowOnLimitAbove * options_.tolerance &&
              rate > kSlowOnLimitRate && best_on_limit(chain, targets.frame)));
        if (slow) return RunEnd::OutOfReach;
        window = 0;
        window_start = best_residual_;
      }
    } else if (++window >= options_.stall_iterations) {
      // Without limits: a run that creeps within kCreepBelow tolerances of the target (the
      // nearly straight two-bone leg under CCD: 0.4 um per iteration at 0.2 mm, to the cap, on
      // a real trial; issue 13) and at that rate would not reach the tolerance by the cap ends.
      const double rate = best_residual_ / window_start;
      const double windows_left = static_cast<double>(options_.max_iterations - iterations) /
                                  static_cast<double>(window);
      if (iterations >= kSlowFrom && best_residual_ < kCreepBelow * options_.tolerance &&
          rate > kSlowRate && best_residual_ * std::pow(rate, windows_left) > options_.tolerance) {
        return RunEnd::OutOfReach;
      }
      window = 0;
      window_start = best_residual_;
    }
  }
  return RunEnd::Done;
}

bool IterativeSolver::extrapolate(const Chain& chain, const ChainTargets& targets,
                                  const JointArray<Vec3>& before, bool has_step,
                                  double& residual) noexcept {
  const std::size_t tip = chain.joint_count - 1;
  double dot = 0.0;
  double previous_sq = 0.0;
  double now_sq = 0.0;
  for (std::size_t i = 1; i <= tip; ++i) {
    const Vec3 now = joints_[i] - before[i];
    dot += now.dot(step_[i]);
    previous_sq += step_[i].squaredNorm();
    now_sq += now.squaredNorm();
    step_[i] = now;
  }
  if (!has_step) return false;
  if (previous_sq < kTinyStepSq || now_sq < kTinyStepSq) return false;
  const double ratio = dot / previous_sq;
  if (!(ratio > 0.0 && ratio < kMaxRatio && dot > kMinCosine * std::sqrt(previous_sq * now_sq))) {
    return false;
  }
  // Linear convergence with ratio q leaves q/(1-q) times the last step to go (geometric series).
  const double ahead = std::min(ratio / (1.0 - ratio), kMaxAhead);
  saved_joints_ = joints_;
  saved_directions_ = directions_;
  for (std::size_t i = 0; i < tip; ++i) {
    const Vec3 from = joints_[i] + (i == 0 ? Vec3::Zero() : Vec3(ahead * step_[i]));
    const Vec3 d = joints_[i + 1] + ahead * step_[i + 1] - from;
    const double n = d.norm();
    if (n > 1e-12) directions_[i] = d / n;
  }
  constrain_all(chain, targets.frame, directions_);
  place_joints(chain, targets.root, directions_, joints_);
  const double extrapolated = (joints_[tip] - targets.tip).norm();
  if (extrapolated < residual) {
    residual = extrapolated;
    return true;
  }
  joints_ = saved_joints_;
  directions_ = saved_directions_;
  return false;
}

bool IterativeSolver::best_on_limit(const Chain& chain, const Mat3& frame) const noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 reference = segment_reference(best_directions_, i, frame);
    if (on_limit(chain, i, best_directions_[i], reference, frame, kOnLimitSlack)) return true;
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
