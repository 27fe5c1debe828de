#pragma once

#include <string_view>

#include "solver/fabrik_solver.hpp"
#include "solver/solve_support.hpp"
#include "solver/solver.hpp"

namespace legik {

//! Weighted least squares over joint angles (Levenberg-Marquardt, fixed-size Eigen, analytic
//! Jacobian). Parameters: the swing of each Ball segment (2) and the flexion
//! of each Hinge segment (1), relative to the parent segment (chain.hpp), so lengths are exact by
//! construction. Cost, all terms squared:
//! - lsq_tip_weight * |tip - targets.tip| (when the tip target is finite),
//! - weight[j] * |joint j - observed[j]| for every visible observed joint j >= 1,
//! - lsq_limit_weight * (radians outside the cone or hinge range) per segment (soft limits),
//! - lsq_seed_weight * |q - q_seed| when a seed is given (ChainTargets::seed), else
//!   lsq_prior_weight * |q - q_previous| (temporal prior, after a converged previous frame).
//! With a tip target (lsq_fabrik_start) Levenberg-Marquardt starts from FABRIK's solve from the
//! start pose (the warm start when there is one, else the seed or the rest pose; a seed always
//! sets the seed term); when that solve ends away from the target on a chain
//! with limits, its pose (the best feasible one) is the result. The result is clamped to the
//! hard limits (the start pose is kept when it scores better), and when the regularisation left
//! the tip outside the tolerance FABRIK closes the gap from there. The reported iterations are
//! FABRIK's iterations plus Levenberg-Marquardt's steps. With a missing (NaN) tip target the
//! chain is solved from the visible observed joints (Degraded, residual NaN); with neither,
//! InvalidInput. An unreachable target without visible observed joints gives the straight chain
//! (Degraded).
class LsqSolver final : public Solver {
 public:
  static constexpr int kMaxParams = 2 * static_cast<int>(kMaxChainJoints - 1);
  static constexpr int kMaxResiduals = 3 + 3 * static_cast<int>(kMaxChainJoints - 1) +
                                       static_cast<int>(kMaxChainJoints - 1) + 2 * kMaxParams;
  using Params = Eigen::Matrix<double, kMaxParams, 1>;
  using Residuals = Eigen::Matrix<double, kMaxResiduals, 1>;

  explicit LsqSolver(const SolverOptions& options) noexcept
      : options_(options), fabrik_(fabrik_options(options)) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "lsq"; }
  SolveStatus solve(const Chain& chain, const ChainTargets& targets,
                    ChainResult& out) noexcept override;
  void reset() noexcept override {
    warm_.reset();
    fabrik_.reset();
    has_previous_ = false;
  }
  void save_state() noexcept override {
    saved_warm_ = warm_;
    saved_previous_ = previous_;
    saved_has_previous_ = has_previous_;
    fabrik_.save_state();
  }
  void restore_state() noexcept override {
    warm_ = saved_warm_;
    previous_ = saved_previous_;
    has_previous_ = saved_has_previous_;
    fabrik_.restore_state();
  }

 private:
  void params_from_directions(const Chain& chain, const Mat3& frame) noexcept;
  void directions_from_params(const Chain& chain, const Mat3& frame, const Params& q) noexcept;
  //! Fills r(q) (first `count` rows used); returns the squared norm.
  double residuals(const Chain& chain, const ChainTargets& targets, const Params& q,
                   Residuals& r) noexcept;
  //! The Jacobian of residuals() at q_ (directions_ must be at q_), analytic; false (nothing
  //! written) near swing_basis's fallback axis, where forward differences take over.
  bool analytic_jacobian(const Chain& chain, const ChainTargets& targets) noexcept;
  int minimise(const Chain& chain, const ChainTargets& targets, const Stopwatch& clock, int max_steps) noexcept;
  //! Sequence acceleration of the steps. Gauss-Newton converges only linearly where the tip's
  //! near-hard constraint curves against the seed term: on the real trials, 30 steps each
  //! overshooting by ~0.9 of the last one along a valley (issue 13). When this accepted step
  //! (step_) and the previous one (last_step_, valid if has_step) lie on one line and shrink by
  //! a ratio q, |q| < 1 (q < 0: they alternate), tries q_ moved q / (1 - q) steps further (the
  //! geometric series' limit) and keeps it when it lowers `cost` (updated, with q_ and r_);
  //! true when kept. Always records step_ in last_step_.
  bool extrapolate(const Chain& chain, const ChainTargets& targets, bool has_step,
                   double& cost) noexcept;
  //! The start solve's options: lsq's own, without a warm start (lsq passes its start pose).
  static SolverOptions fabrik_options(SolverOptions options) noexcept {
    options.warm_start = false;
    return options;
  }

  SolverOptions options_;
  WarmStart warm_{WarmStart::Mode::Predicted};
  JointArray<Vec3> directions_{};
  JointArray<Vec3> joints_{};
  JointArray<int> offset_{};  //!< first parameter of each segment
  int param_count_ = 0;
  int residual_count_ = 0;
  Params q_ = Params::Zero();
  Params trial_ = Params::Zero();
  Params previous_ = Params::Zero();
  bool has_previous_ = false;
  WarmStart saved_warm_{WarmStart::Mode::Predicted};
  Params saved_previous_ = Params::Zero();
  bool saved_has_previous_ = false;
  Residuals r_ = Residuals::Zero();
  Residuals r_plus_ = Residuals::Zero();
  Params seed_ = Params::Zero();
  Params start_ = Params::Zero();  //!< where Levenberg-Marquardt started
  bool has_seed_ = false;  //!< this solve has the seed term (lsq_seed_weight)
  FabrikSolver fabrik_;
  ChainTargets fabrik_targets_{};
  JointArray<Vec3> fabrik_start_{};  //!< the warm start, when lsq has a seed
  ChainResult fabrik_result_{};
  Eigen::Matrix<double, kMaxResiduals, kMaxParams> jacobian_ =
      Eigen::Matrix<double, kMaxResiduals, kMaxParams>::Zero();
  Eigen::Matrix<double, kMaxParams, kMaxParams> hessian_ =  //!< J^T J at q_ (lower triangle)
      Eigen::Matrix<double, kMaxParams, kMaxParams>::Zero();
  Eigen::Matrix<double, kMaxParams, kMaxParams> normal_ =  //!< damped J^T J, then its factor
      Eigen::Matrix<double, kMaxParams, kMaxParams>::Zero();
  Params gradient_ = Params::Zero();
  Params step_ = Params::Zero();
  Params last_step_ = Params::Zero();
};

}  // namespace legik
