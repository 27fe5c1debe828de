#include "solver/lsq_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"

namespace legik {

namespace {

constexpr double kStep = 1e-6;     // central-difference step, radians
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
    initial_directions(chain, targets, options_, warm_, directions_);
    offset_.fill(0);
    param_count_ = 0;
    for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
      offset_[i] = param_count_;
      param_count_ += chain.kinds[i] == JointKind::Hinge ? 1 : 2;
    }
    params_from_directions(chain, targets.frame);
    iterations = minimise(chain, targets);
    directions_from_params(chain, targets.frame, q_);
    constrain_all(chain, targets.frame, directions_);
    place_joints(chain, targets.root, directions_, joints_);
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
  if (has_previous_) {
    r.segment(row, param_count_) =
        std::sqrt(options_.lsq_prior_weight) * (q - previous_).head(param_count_);
    row += param_count_;
  }
  residual_count_ = row;
  return r.head(row).squaredNorm();
}

int LsqSolver::minimise(const Chain& chain, const ChainTargets& targets) noexcept {
  double cost = residuals(chain, targets, q_, r_);
  double lambda = 1e-3;
  int iterations = 0;
  const double min_decrease = 1e-2 * options_.lsq_tip_weight * options_.tolerance * options_.tolerance;
  while (iterations < options_.max_iterations && cost > 1e-24) {
    ++iterations;
    const int m = residual_count_;
    jacobian_.setZero();
    for (int k = 0; k < param_count_; ++k) {
      trial_ = q_;
      trial_[k] += kStep;
      residuals(chain, targets, trial_, r_plus_);
      trial_[k] = q_[k] - kStep;
      residuals(chain, targets, trial_, r_minus_);
      jacobian_.col(k).head(m) = (r_plus_.head(m) - r_minus_.head(m)) / (2.0 * kStep);
    }
    residual_count_ = m;
    normal_.noalias() = jacobian_.transpose() * jacobian_;
    gradient_.noalias() = jacobian_.transpose() * r_;
    if (gradient_.lpNorm<Eigen::Infinity>() < 1e-14) break;
    for (int k = 0; k < kMaxParams; ++k) {
      normal_(k, k) += lambda * normal_(k, k) + (k < param_count_ ? 1e-12 : 1.0);
    }
    ldlt_.compute(normal_);
    step_ = ldlt_.solve(-gradient_);
    trial_ = q_ + step_;
    const double trial_cost = residuals(chain, targets, trial_, r_plus_);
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
      lambda = std::max(lambda / 3.0, 1e-9);
      if (tiny) break;
    } else {
      residuals(chain, targets, q_, r_);  // restore the row layout of the current point
      lambda *= 4.0;
      if (lambda > 1e9) break;
    }
  }
  return iterations;
}

}  // namespace legik
