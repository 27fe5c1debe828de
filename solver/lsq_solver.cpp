#include "solver/lsq_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"

namespace legik {

namespace {

constexpr double kStep = 1e-7;     // forward-difference step, radians
constexpr double kMinStep = 1e-7;  // radians: a smaller LM step ends the solve
constexpr double kMinRelativeDecrease = 1e-4;  // of the cost: a step that gains less ends it
constexpr double kLimitedLambda = 10.0;        // initial damping on a chain with limits
constexpr int kRefineSteps = 12;  // LM steps after a start solve that converged within limits
// Extrapolation (LsqSolver::extrapolate): only after two accepted steps that lie nearly on one
// line (|cosine| above kMinCosine) and shrink by a ratio of magnitude below kMaxRatio; at most
// kMaxAhead last steps ahead.
constexpr double kMinCosine = 0.95;
constexpr double kMaxRatio = 0.999;
constexpr double kMaxAhead = 100.0;

bool visible(const ChainTargets& t, std::size_t j) noexcept {
  return t.weight[j] > 0.0 && std::isfinite(t.weight[j]) && all_finite(t.observed[j]);
}

bool any_visible(const Chain& chain, const ChainTargets& t) noexcept {
  for (std::size_t j = 1; j < chain.joint_count; ++j) {
    if (visible(t, j)) return true;
  }
  return false;
}

Mat3 skew(const Vec3& v) noexcept {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

//! Distance from the target of the tip placed from the root along `directions`.
double tip_miss(const Chain& chain, const ChainTargets& targets,
                const JointArray<Vec3>& directions) noexcept {
  Vec3 tip = targets.root;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) tip += directions[i] * chain.lengths[i];
  return (tip - targets.tip).norm();
}

bool lsq_inputs_valid(const Chain& chain, const ChainTargets& t) noexcept {
  return chain.valid() && all_finite(t.root) && frame_valid(t.frame) &&
         (all_finite(t.tip) || any_visible(chain, t));
}

//! step = -A^-1 g for the symmetric positive definite leading n x n block of A (lower triangle
//! used; overwritten by its Cholesky factor). Entries past n of step are zeroed.
void solve_normal(Eigen::Matrix<double, LsqSolver::kMaxParams, LsqSolver::kMaxParams>& a, int n,
                  const LsqSolver::Params& g, LsqSolver::Params& step) noexcept {
  for (int j = 0; j < n; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
    d = std::sqrt(std::max(d, 1e-300));
    a(j, j) = d;
    for (int i = j + 1; i < n; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= a(i, k) * a(j, k);
      a(i, j) = v / d;
    }
  }
  step.setZero();
  for (int i = 0; i < n; ++i) {  // L y = -g
    double v = -g[i];
    for (int k = 0; k < i; ++k) v -= a(i, k) * step[k];
    step[i] = v / a(i, i);
  }
  for (int i = n; i-- > 0;) {  // L^T x = y
    double v = step[i];
    for (int k = i + 1; k < n; ++k) v -= a(k, i) * step[k];
    step[i] = v / a(i, i);
  }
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
      // Without limits the start pose is first turned about the root to point at the target:
      // FABRIK from a pose whose tip is far off (the rest pose in mid-swing) can fold the foot
      // over, a basin Levenberg-Marquardt then took a dozen steps to leave (issue 13). (With
      // limits the turn can take the hip out of its cone: the start pose is kept.)
      // With a seed, the previous frame's converged solve (predicted, aimed at the target) is
      // the start when its tip lands nearer the target than the seed's: the seed still sets
      // the regularisation. From the rest pose as the seed of the plain variants LM travelled
      // up to 30 steps to the basin it had found the frame before (issue 13, Capture0002.c3d);
      // the tracked model's seed, built to reach the target, stays the start.
      fabrik_targets_ = targets;
      if (source == SeedSource::Seed && options_.warm_start &&
          warm_.load(chain, targets, options_.reseed_distance, fabrik_start_) &&
          tip_miss(chain, targets, fabrik_start_) < tip_miss(chain, targets, directions_)) {
        directions_ = fabrik_start_;
      }
      if (!has_constraints(chain)) aim_at_target(chain, targets, directions_);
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
    // A start solve that reached the target within the limits leaves Levenberg-Marquardt a
    // refinement (toward the seed or the previous pose, against the soft-limit kinks): it gets
    // kRefineSteps. On sample14's heel-less constrained chain such refinements ran 20-30 steps
    // for a cost gain of 1-3 % (issue 13).
    const bool refine_only = has_tip && options_.lsq_fabrik_start && has_constraints(chain) &&
                             fabrik_result_.status == SolveStatus::Converged;
    if (!outside_limits && !deadline_passed(options_, clock)) {
      iterations += minimise(chain, targets, clock,
                             refine_only ? std::min(kRefineSteps, options_.max_iterations) : options_.max_iterations);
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

int LsqSolver::minimise(const Chain& chain, const ChainTargets& targets, const Stopwatch& clock,
                        int max_steps) noexcept {
  double cost = residuals(chain, targets, q_, r_);
  int iterations = 0;
  const double min_decrease = 1e-2 * options_.lsq_tip_weight * options_.tolerance * options_.tolerance;
  bool fresh = true;  // q_ moved: the Jacobian must be recomputed
  bool has_step = false;  // last_step_ holds the previous accepted step (for extrapolate)
  const bool limited = has_constraints(chain);
  // With limits the start (FABRIK's pose, on or near a limit) sits where the soft-limit rows
  // kink: the undamped step overshoots by a radian and was rejected eight times in a row on the
  // real trials, two thirds of all steps (issue 13). There the damping starts where those
  // solves first accepted a step.
  double lambda = limited ? kLimitedLambda : 1e-3;
  double nu = 2.0;  // the growth of lambda over consecutive rejected steps
  while (iterations < max_steps && cost > 1e-24) {
    ++iterations;
    const int m = residual_count_;
    if (fresh) {
      if (!analytic_jacobian(chain, targets)) {
        // Forward differences from r_ (the residuals at q_): one evaluation per parameter.
        for (int k = 0; k < param_count_; ++k) {
          trial_ = q_;
          trial_[k] += kStep;
          residuals(chain, targets, trial_, r_plus_);
          jacobian_.col(k).head(m) = (r_plus_.head(m) - r_.head(m)) / kStep;
        }
      }
      residual_count_ = m;
      // Only the used m x p block: the fixed-size maxima (59 x 14) took Eigen's general matrix
      // product and a 14 x 14 factorisation, most of a step's time (perf, issue 13).
      const int p = param_count_;
      for (int a = 0; a < p; ++a) {
        gradient_[a] = jacobian_.col(a).head(m).dot(r_.head(m));
        for (int b = 0; b <= a; ++b) {
          hessian_(a, b) = jacobian_.col(a).head(m).dot(jacobian_.col(b).head(m));
        }
      }
      if (gradient_.head(p).lpNorm<Eigen::Infinity>() < 1e-14) break;
      fresh = false;
    }
    for (int a = 0; a < param_count_; ++a) {
      for (int b = 0; b < a; ++b) normal_(a, b) = hessian_(a, b);
      normal_(a, a) = hessian_(a, a) * (1.0 + lambda) + 1e-12;
    }
    solve_normal(normal_, param_count_, gradient_, step_);
    trial_ = q_ + step_;
    const double trial_cost = residuals(chain, targets, trial_, r_plus_);
    if (trial_cost < cost) {
      // Done when the step no longer moves a joint measurably (1e-7 rad ~ 0.05 um at 0.5 m) or
      // the cost falls by less than 0.1 % of itself and (without limits) by less than 1 % of
      // what a tip error at the tolerance would cost. With limits the soft-limit rows give the
      // cost kinks, and steps that gained 0.01 % each ran to the step cap on the real trials
      // (issue 13): there the relative decrease alone ends the solve. A decrease below a
      // millionth of the cost ends it too: toward a target far out of reach (a mislabelled
      // frame, 1 m beyond the leg) the cost is the squared miss and the steps that follow
      // gain 1e-7 of it each until the cap (issue 13, Capture0002.c3d).
      const double decrease = cost - trial_cost;
      const bool tiny = step_.lpNorm<Eigen::Infinity>() < kMinStep ||
                        decrease < kMinRelativeDecrease * cost ||
                        (decrease < 1e-3 * cost && (limited || decrease < min_decrease));
      // The gain ratio: the actual decrease over the one the damped linear model predicted,
      // h^T (lambda D h - g) for cost |r|^2 with (H + lambda D) h = -g.
      double predicted = 0.0;
      for (int a = 0; a < param_count_; ++a) {
        predicted += step_[a] * (lambda * hessian_(a, a) * step_[a] - gradient_[a]);
      }
      const double rho = predicted > 0.0 ? decrease / predicted : 1.0;
      q_ = trial_;
      r_ = r_plus_;
      cost = trial_cost;
      fresh = true;
      // Madsen, Nielsen & Tingleff (2004), "Methods for non-linear least squares problems",
      // eq. 2.21: a step the model predicted well lowers the damping by up to 3, a poor one
      // raises it, instead of a fixed /3 that made the next step on a soft-limit kink fail.
      const double t = 2.0 * rho - 1.0;
      lambda = std::max(lambda * std::max(1.0 / 3.0, 1.0 - t * t * t), 1e-9);
      nu = 2.0;
      if (tiny) break;
      has_step = !extrapolate(chain, targets, has_step, cost);
    } else {
      lambda *= nu;  // r_ still holds the residuals at q_ (the row layout never changes)
      nu *= 2.0;
      if (lambda > 1e9) break;
    }
    if (deadline_passed(options_, clock)) break;  // q_ is the best point so far
  }
  return iterations;
}

bool LsqSolver::extrapolate(const Chain& chain, const ChainTargets& targets, bool has_step,
                            double& cost) noexcept {
  const int p = param_count_;
  const double dot = step_.head(p).dot(last_step_.head(p));
  const double previous_sq = last_step_.head(p).squaredNorm();
  const double now_sq = step_.head(p).squaredNorm();
  last_step_ = step_;
  if (!has_step || !(previous_sq > 0.0) || !(now_sq > 0.0)) return false;
  const double ratio = dot / previous_sq;
  const bool aligned = std::abs(dot) > kMinCosine * std::sqrt(previous_sq * now_sq);
  if (!(std::abs(ratio) < kMaxRatio && aligned)) return false;
  // Linear convergence with ratio q leaves q / (1 - q) times the last step to go; q < 0 is an
  // iteration that overshoots by a shrinking amount each step (seen on the real trials: -0.88),
  // whose limit lies a fraction of the last step back.
  trial_ = q_ + std::min(ratio / (1.0 - ratio), kMaxAhead) * step_;
  const double extrapolated = residuals(chain, targets, trial_, r_plus_);
  if (extrapolated < cost) {
    q_ = trial_;
    r_ = r_plus_;
    cost = extrapolated;
    return true;
  }
  directions_from_params(chain, targets.frame, q_);  // the Jacobian needs directions_ at q_
  return false;
}

bool LsqSolver::analytic_jacobian(const Chain& chain, const ChainTargets& targets) noexcept {
  // d_i = cos(t) r_i + sin(t)/t (x R_i + y U_i), t = |(x, y)|, with r_i the parent direction
  // (d_{i-1}, or -up of the frame) and (R_i, U_i) = swing_basis(r_i): R_u = L - (L.r) r,
  // R = R_u / |R_u|, U = R x r (L the frame's lateral axis). So dd_i/dq_i is local, and
  // dd_i/dq_k = (dd_i/dr_i) dd_{i-1}/dq_k for a parameter k of an earlier segment.
  const std::size_t segments = chain.joint_count - 1;
  const Vec3 lateral = targets.frame.col(0);
  JointArray<Mat3> d_dr{};               // dd_i/dr_i
  std::array<Vec3, kMaxParams> local{};  // dd_s/dq_k for k of segment s
  for (std::size_t i = 0; i < segments; ++i) {
    const Vec3 r = segment_reference(directions_, i, targets.frame);
    const Vec3 r_u = lateral - lateral.dot(r) * r;
    const double n = r_u.norm();
    if (!(n > 1e-3)) return false;  // near swing_basis's fallback axis: forward differences
    const Vec3 right = r_u / n;
    const Vec3 up = right.cross(r);
    const auto o = static_cast<std::size_t>(offset_[i]);
    double x = 0.0;
    double y = 0.0;
    if (chain.kinds[i] == JointKind::Hinge) {
      const double psi = q_[offset_[i]];
      y = -psi;
      local[o] = -std::sin(psi) * r - std::cos(psi) * up;
    } else {
      x = q_[offset_[i]];
      y = q_[offset_[i] + 1];
    }
    const double t = std::sqrt(x * x + y * y);
    const double c = std::cos(t);
    const double sn = std::sin(t);
    const double k = t > 1e-8 ? sn / t : 1.0;  // sin(t) / t; also d cos(t)/dx = -k x
    if (chain.kinds[i] != JointKind::Hinge) {
      // (dk/dt) / t = (t cos t - sin t) / t^3 (-> -1/3 at 0)
      const double kp = t > 1e-4 ? (t * c - sn) / (t * t * t) : -1.0 / 3.0;
      const Vec3 swing_dir = x * right + y * up;
      local[o] = -k * x * r + kp * x * swing_dir + k * right;
      local[o + 1] = -k * y * r + kp * y * swing_dir + k * up;
    }
    if (i > 0) {  // segment 0's reference is the frame's: fixed
      const Mat3 dright_du = (Mat3::Identity() - right * right.transpose()) / n;
      const Mat3 du_dr = -r * lateral.transpose() - lateral.dot(r) * Mat3::Identity();
      const Mat3 dright = dright_du * du_dr;
      const Mat3 dup = -skew(r) * dright + skew(right);
      d_dr[i] = c * Mat3::Identity() + k * (x * dright + y * dup);
    }
  }
  // dp_j/dq_k = sum over segments i < j of length_i dd_i/dq_k.
  JointArray<Vec3> dp{};
  int row = 0;
  const bool has_tip = all_finite(targets.tip);
  const double tip_w = std::sqrt(options_.lsq_tip_weight);
  for (std::size_t s = 0; s < segments; ++s) {
    const int count = chain.kinds[s] == JointKind::Hinge ? 1 : 2;
    for (int c = 0; c < count; ++c) {
      const int k = offset_[s] + c;
      Vec3 g = local[static_cast<std::size_t>(k)];
      for (std::size_t j = 0; j <= s; ++j) dp[j].setZero();
      for (std::size_t i = s; i < segments; ++i) {
        if (i > s) g = d_dr[i] * g;
        dp[i + 1] = dp[i] + chain.lengths[i] * g;
      }
      row = 0;
      if (has_tip) {
        jacobian_.col(k).segment<3>(row) = tip_w * dp[segments];
        row += 3;
      }
      for (std::size_t j = 1; j < chain.joint_count; ++j) {
        if (!visible(targets, j)) continue;
        jacobian_.col(k).segment<3>(row) = std::sqrt(targets.weight[j]) * dp[j];
        row += 3;
      }
    }
  }
  // Soft limits (rows of q only): the distance to the cone's nearest point has the unit vector
  // from that point as its gradient; a hinge's excess is linear in its angle.
  const double limit_w = std::sqrt(options_.lsq_limit_weight);
  jacobian_.block(row, 0, residual_count_ - row, param_count_).setZero();
  for (std::size_t i = 0; i < segments; ++i) {
    const JointLimit& l = chain.limits[i];
    const int o = offset_[i];
    if (chain.kinds[i] == JointKind::Hinge) {
      const HingeRange range = hinge_range(l);
      if (q_[o] < range.min_rad) jacobian_(row, o) = -limit_w;
      if (q_[o] > range.max_rad) jacobian_(row, o) = limit_w;
    } else if (l.active) {
      const Vec2 swing = q_.segment<2>(o);
      const Vec2 out = swing - clamp_swing_to_cone(swing, l);
      const double e = out.norm();
      if (e > 0.0) {
        jacobian_(row, o) = limit_w * out.x() / e;
        jacobian_(row, o + 1) = limit_w * out.y() / e;
      }
    }
    ++row;
  }
  const auto diagonal = [&](double weight) {
    const double w = std::sqrt(weight);
    for (int k = 0; k < param_count_; ++k) jacobian_(row + k, k) = w;
    row += param_count_;
  };
  if (has_previous_ && !has_seed_) diagonal(options_.lsq_prior_weight);
  if (has_seed_) diagonal(options_.lsq_seed_weight);
  return true;
}

}  // namespace legik
