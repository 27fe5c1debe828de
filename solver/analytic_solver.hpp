#pragma once

#include <string_view>

#include "solver/solve_support.hpp"
#include "solver/solver.hpp"

namespace legik {

//! Closed-form two-bone IK (law of cosines) for joints 0-1-2, with a bend plane chosen in order:
//! 1. targets.pole when has_pole (and not collinear with root -> sub-target);
//! 2. for a Hinge at joint 1 (no usable pole): the plane in which the shank lies in the knee's hinge
//!    plane (closed form), bending toward the forward side;
//! 3. the start pose's thigh (targets.seed, else the warm start; skipped for the rest pose);
//! 4. the frame's forward axis, then its up axis (when forward is collinear).
//! Chains with more than 3 joints keep segments 2.. rigid (the foot) in the start pose's
//! orientation (seed, else warm start, else rest), rotated about the root-target plane just enough
//! that joint 2 becomes reachable by the two bones; the two bones then place joint 2 exactly.
//! When the tail leaves its constraint relative to the new shank it is clamped and the two-bone
//! solve repeated (at most 4 passes; iterations reports the passes). 2-joint chains point their
//! segment at the target. Every constraint is applied at the end; if that moves the tip (e.g. a
//! pole that disagrees with a hinge), the result is Degraded.
class AnalyticSolver final : public Solver {
 public:
  explicit AnalyticSolver(const SolverOptions& options) noexcept : options_(options) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "analytic"; }
  SolveStatus solve(const Chain& chain, const ChainTargets& targets,
                    ChainResult& out) noexcept override;
  void reset() noexcept override { warm_.reset(); }
  void save_state() noexcept override { saved_warm_ = warm_; }
  void restore_state() noexcept override { warm_ = saved_warm_; }

 private:
  //! Joint 2's position: the target minus the rigid tail, rotated into the two-bone annulus.
  Vec3 sub_target(const Chain& chain, const ChainTargets& targets) noexcept;
  //! Applies the constraints of segments 2..; true when one of them changed.
  bool constrain_tail(const Chain& chain, const Mat3& frame) noexcept;
  void solve_two_bone(const Chain& chain, const ChainTargets& targets, const Vec3& sub,
                      bool start_is_rest) noexcept;

  SolverOptions options_;
  WarmStart warm_;
  WarmStart saved_warm_;
  JointArray<Vec3> directions_{};
  JointArray<Vec3> joints_{};
};

}  // namespace legik
