#include "solver/lsq_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"

namespace legik {

namespace {

constexpr double kStep = 1e-7;     // forward-difference step, radians
constexpr double kMinStep = 1e-7;  // radians: a smaller LM step ends the solve

bool visible(const ChainTargets& t, std::size_t j) noexcept {
  return t.weight[j] > 0.0 && std::isfinite(t.weight[j]) && all_finite(t.observed[j]);
}

bool any_visible(const Chain& chain, const ChainTargets& t) noexcept {
  for (std::size_t j = 1; j < chain.joint_count; ++j) {
    if (visible(t, j)) return true;
  }
  return false;
}

bool lsq_inputs_valid(const Chain& chain, const ChainTargets& t) noexcept {
  return chain.valid() && all_finite(t.root) && frame_valid(t.frame) &&
         (all_finite(t.tip) || any_visible(chain, t));
}

}  // namespace

SolveStatus LsqSolver::solve(const Chain& chain, const ChainTargets& targets,
                             ChainResult& out) noexcept {
  const Stopwatch clock;
  if (!lsq_inputs_valid(chain, targets)) return fail_invalid(out, clock);
  const bool has_tip = all_finite(targets.tip);
  const bool observed = any_visible(chain, targets);
  int iterations = 0;
  if (has_tip && !observed && (targets.tip - targets.root).norm() >= chain.reach()) {
    solve_straight(chain, targets, directions_, joints_);
  } else {
    const SeedSource source = initial_directions(chain, targets, options_, warm_, directions_);
    offset_.fill(0);
    param_count_ = 0;
    for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
      offset_[i] = param_count_;
      param_count_ += chain.kinds[i] == JointKind::Hinge ? 1 : 2;
    }
    has_seed_ = source == SeedSource::Seed && options_.lsq_seed_weight > 0.0;
    if (has_seed_) {
      params_from_directions(chain, targets.frame);
      seed_ = q_;
    }
    if (has_tip && options_.lsq_fabrik_start) {
      // FABRIK from the same start pose puts the tip on the target (with limits: as near as the
      // limits let it) in a few cheap iterations; Levenberg-Marquardt then only refines.
      fabrik_targets_ = targets;
      place_joints(chain, targets.root, directions_, fabrik_targets_.seed);
      fabrik_targets_.has_seed = true;
      fabrik_.solve(chain, fabrik_targets_, fabrik_result_);
      iterations += fabrik_result_.iterations;
      if (fabrik_result_.status != SolveStatus::InvalidInput) {
        (void)directions_from_joints(chain, fabrik_result_.joints, directions_);
      }
    }
    params_from_directions(chain, targets.frame);
    start_ = q_;
    // A start solve that ended away from the target on a chain with limits has found the target
    // outside what the limits reach (or deadlocked): its pose is the best feasible one, and soft
    // limits clamped afterwards cannot do better.
    const bool outside_limits = has_tip && options_.lsq_fabrik_start && has_constraints(chain) &&
                                fabrik_result_.status == SolveStatus::Degraded;
    if (!outside_limits && !deadline_passed(options_, clock)) {
      iterations += minimise(chain, targets, clock);
    }
    directions_from_params(chain, targets.frame, q_);
    constrain_all(chain, targets.frame, directions_);
    // The hard limits can undo what the soft ones allowed: keep the start pose (within the
    // limits) when it scores better than the clamped result.
    params_from_directions(chain, targets.frame);
    if (residuals(chain, targets, start_, r_plus_) < residuals(chain, targets, q_, r_)) q_ = start_;
    directions_from_params(chain, targets.frame, q_);
    constrain_all(chain, targets.frame, directions_);
    place_joints(chain, targets.root, directions_, joints_);
    // The regularisation leaves the tip a fraction of a millimetre short: FABRIK from the result
    // closes that gap in an iteration or two (kept only when it is closer).
    const std::size_t tip = chain.joint_count - 1;
    if (has_tip && options_.lsq_fabrik_start && !outside_limits &&
        (joints_[tip] - targets.tip).norm() > options_.tolerance && !deadline_passed(options_, clock)) {
      fabrik_targets_.seed = joints_;
      fabrik_.solve(chain, fabrik_targets_, fabrik_result_);
      iterations += fabrik_result_.iterations;
      if (fabrik_result_.status != SolveStatus::InvalidInput &&
          fabrik_result_.residual < (joints_[tip] - targets.tip).norm() &&
          directions_from_joints(chain, fabrik_result_.joints, directions_)) {
        place_joints(chain, targets.root, directions_, joints_);
      }
    }
  }
  const double residual = has_tip ? (joints_[chain.joint_count - 1] - targets.tip).norm()
                                  : std::numeric_limits<double>::quiet_NaN();
  const bool converged = residual <= options_.tolerance;
  warm_.store(chain, targets.frame, directions_, converged);
  params_from_directions(chain, targets.frame);
  previous_ = q_;
  has_previous_ = converged;
  return finish(chain, joints_, converged ? SolveStatus::Converged : SolveStatus::Degraded,
                iterations, residual, clock, out);
}

void LsqSolver::params_from_directions(const Chain& chain, const Mat3& frame) noexcept {
  q_.setZero();
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 reference = segment_reference(directions_, i, frame);
    const SwingBasis basis = swing_basis(reference, frame);
    if (chain.kinds[i] == JointKind::Hinge) {
      q_[offset_[i]] = hinge_angle(directions_[i], reference, basis);
    } else {
      q_.segment<2>(offset_[i]) = swing_of(directions_[i], reference, basis);
    }
  }
}

void LsqSolver::directions_from_params(const Chain& chain, const Mat3& frame,
                                       const Params& q) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 reference = segment_reference(directions_, i, frame);
    const Vec2 swing = chain.kinds[i] == JointKind::Hinge ? Vec2(0.0, -q[offset_[i]])
                                                          : Vec2(q.segment<2>(offset_[i]));
    directions_[i] = direction_from_swing(swing, reference, swing_basis(reference, frame));
  }
}

double LsqSolver::residuals(const Chain& chain, const ChainTargets& targets, const Params& q,
                            Residuals& r) noexcept {
  directions_from_params(chain, targets.frame, q);
  place_joints(chain, targets.root, directions_, joints_);
  int row = 0;
  const std::size_t tip = chain.joint_count - 1;
  if (all_finite(targets.tip)) {
    r.segment<3>(row) = std::sqrt(options_.lsq_tip_weight) * (joints_[tip] - targets.tip);
    row += 3;
  }
  for (std::size_t j = 1; j < chain.joint_count; ++j) {
    if (!visible(targets, j)) continue;
    r.segment<3>(row) = std::sqrt(targets.weight[j]) * (joints_[j] - targets.observed[j]);
    row += 3;
  }
  const double limit_w = std::sqrt(options_.lsq_limit_weight);
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const JointLimit& l = chain.limits[i];
    double excess = 0.0;
    if (chain.kinds[i] == JointKind::Hinge) {
      const HingeRange range = hinge_range(l);
      excess = std::max({0.0, range.min_rad - q[offset_[i]], q[offset_[i]] - range.max_rad});
    } else if (l.active) {
      excess = cone_violation(q.segment<2>(offset_[i]), l);
    }
    r[row++] = limit_w * excess;
  }
  if (has_previous_ && !has_seed_) {  // the seed term replaces the temporal prior
    r.segment(row, param_count_) =
        std::sqrt(options_.lsq_prior_weight) * (q - previous_).head(param_count_);
    row += param_count_;
  }
  if (has_seed_) {
    r.segment(row, param_count_) =
        std::sqrt(options_.lsq_seed_weight) * (q - seed_).head(param_count_);
    row += param_count_;
  }
  residual_count_ = row;
  return r.head(row).squaredNorm();
}

int LsqSolver::minimise(const Chain& chain, const ChainTargets& targets,
                        const Stopwatch& clock) noexcept {
  double cost = residuals(chain, targets, q_, r_);
  double lambda = 1e-3;
  int iterations = 0;
  const double min_decrease = 1e-2 * options_.lsq_tip_weight * options_.tolerance * options_.tolerance;
  bool fresh = true;  // q_ moved: the Jacobian must be recomputed
  while (iterations < options_.max_iterations && cost > 1e-24) {
    ++iterations;
    const int m = residual_count_;
    if (fresh) {
      jacobian_.setZero();
      // Forward differences from r_ (the residuals at q_): one evaluation per parameter.
      for (int k = 0; k < param_count_; ++k) {
        trial_ = q_;
        trial_[k] += kStep;
        residuals(chain, targets, trial_, r_plus_);
        jacobian_.col(k).head(m) = (r_plus_.head(m) - r_.head(m)) / kStep;
      }
      residual_count_ = m;
      hessian_.noalias() = jacobian_.transpose() * jacobian_;
      gradient_.noalias() = jacobian_.transpose() * r_;
      if (gradient_.lpNorm<Eigen::Infinity>() < 1e-14) break;
      fresh = false;
    }
    normal_ = hessian_;
    for (int k = 0; k < kMaxParams; ++k) {
      normal_(k, k) += lambda * normal_(k, k) + (k < param_count_ ? 1e-12 : 1.0);
    }
    ldlt_.compute(normal_);
    step_ = ldlt_.solve(-gradient_);
    trial_ = q_ + step_;
    const double trial_cost = residuals(chain, targets, trial_, r_plus_);
    if (std::getenv("LEGIK_TRACE")) std::fprintf(stderr, "L %d cost %.6e trial %.6e lambda %.1e step %.2e\n", iterations, cost, trial_cost, lambda, step_.lpNorm<Eigen::Infinity>());
    if (trial_cost < cost) {
      // Done when the step no longer moves a joint measurably (1e-7 rad ~ 0.05 um at 0.5 m) or
      // the cost falls by less than 1 % of what a tip error at the tolerance would cost and by
      // less than 0.1 % of itself.
      const double decrease = cost - trial_cost;
      const bool tiny = step_.lpNorm<Eigen::Infinity>() < kMinStep ||
                        (decrease < min_decrease && decrease < 1e-3 * cost);
      q_ = trial_;
      r_ = r_plus_;
      cost = trial_cost;
      fresh = true;
      lambda = std::max(lambda / 3.0, 1e-9);
      if (tiny) break;
    } else {
      residuals(chain, targets, q_, r_);  // restore the row layout of the current point
      lambda *= 4.0;
      if (lambda > 1e9) break;
    }
    if (deadline_passed(options_, clock)) break;  // q_ is the best point so far
  }
  return iterations;
}

}  // namespace legik
