#pragma once

#include <string_view>

#include <Eigen/Cholesky>

#include "solver/solve_support.hpp"
#include "solver/solver.hpp"

namespace legik {

//! Weighted least squares over joint angles (Levenberg-Marquardt, fixed-size Eigen, numeric
//! central-difference Jacobian). Parameters: the swing of each Ball segment (2) and the flexion
//! of each Hinge segment (1), relative to the parent segment (chain.hpp), so lengths are exact by
//! construction. Cost, all terms squared:
//! - lsq_tip_weight * |tip - targets.tip| (when the tip target is finite),
//! - weight[j] * |joint j - observed[j]| for every visible observed joint j >= 1,
//! - lsq_limit_weight * (radians outside the cone or hinge range) per segment (soft limits),
//! - lsq_prior_weight * |q - q_previous| (temporal prior, after a converged previous frame).
//! The result is then clamped to the hard limits. With a missing (NaN) tip target the chain is
//! solved from the visible observed joints (Degraded, residual NaN); with neither, InvalidInput.
//! An unreachable target without visible observed joints gives the straight chain (Degraded).
class LsqSolver final : public Solver {
 public:
  static constexpr int kMaxParams = 2 * static_cast<int>(kMaxChainJoints - 1);
  static constexpr int kMaxResiduals = 3 + 3 * static_cast<int>(kMaxChainJoints - 1) +
                                       static_cast<int>(kMaxChainJoints - 1) + kMaxParams;
  using Params = Eigen::Matrix<double, kMaxParams, 1>;
  using Residuals = Eigen::Matrix<double, kMaxResiduals, 1>;

  explicit LsqSolver(const SolverOptions& options) noexcept : options_(options) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "lsq"; }
  SolveStatus solve(const Chain& chain, const ChainTargets& targets,
                    ChainResult& out) noexcept override;
  void reset() noexcept override {
    warm_.reset();
    has_previous_ = false;
  }

 private:
  void params_from_directions(const Chain& chain, const Mat3& frame) noexcept;
  void directions_from_params(const Chain& chain, const Mat3& frame, const Params& q) noexcept;
  //! Fills r(q) (first `count` rows used); returns the squared norm.
  double residuals(const Chain& chain, const ChainTargets& targets, const Params& q,
                   Residuals& r) noexcept;
  int minimise(const Chain& chain, const ChainTargets& targets) noexcept;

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
  Residuals r_ = Residuals::Zero();
  Residuals r_plus_ = Residuals::Zero();
  Residuals r_minus_ = Residuals::Zero();
  Eigen::Matrix<double, kMaxResiduals, kMaxParams> jacobian_ =
      Eigen::Matrix<double, kMaxResiduals, kMaxParams>::Zero();
  Eigen::Matrix<double, kMaxParams, kMaxParams> normal_ =
      Eigen::Matrix<double, kMaxParams, kMaxParams>::Zero();
  Params gradient_ = Params::Zero();
  Params step_ = Params::Zero();
  Eigen::LDLT<Eigen::Matrix<double, kMaxParams, kMaxParams>> ldlt_{kMaxParams};
};

}  // namespace legik
