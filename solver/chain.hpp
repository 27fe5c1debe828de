#pragma once

#include <cstddef>
#include <limits>
#include <string>

#include "solver/solve_status.hpp"
#include "solver/types.hpp"

namespace legik {

//! The thesis's per-joint limit: an irregular cone given by four half-angles in degrees, measured
//! from the parent segment's direction toward the chain frame's up/down/left/right axes.
struct JointLimit {
  bool active = false;
  double up_deg = 180.0;
  double down_deg = 180.0;
  double left_deg = 180.0;
  double right_deg = 180.0;
};

enum class JointKind {
  Ball,   ///< free or four-angle cone (hip, ankle)
  Hinge,  ///< one axis, bends only toward the chain frame's forward side (the knee)
};

//! The constant model of one chain (root -> ... -> tip): built and validated once, never per frame.
//! Joint 0 is the root (an input), joint joint_count-1 is the tip (the effector target).
struct Chain {
  std::string name;                           //!< e.g. "left", "right"
  std::size_t joint_count = 0;                //!< 2..kMaxChainJoints
  JointArray<double> lengths{};               //!< lengths[i] = |joint i+1 - joint i| in metres
  JointArray<JointLimit> limits{};            //!< limits[i] constrains segment i (joint i -> i+1)
  JointArray<JointKind> kinds{};              //!< kind of joint i (joint 0 = root)

  [[nodiscard]] std::size_t segment_count() const noexcept { return joint_count - 1; }
  [[nodiscard]] double reach() const noexcept;
  //! Throws std::invalid_argument naming the chain and the bad field.
  void validate() const;
};

//! Per-frame inputs of one chain. Fixed-size: filling it allocates nothing.
struct ChainTargets {
  Vec3 root = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  //!< joint 0 position
  Vec3 tip = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());   //!< effector target
  //! Chain frame (columns: lateral = left-to-right, forward, up), e.g. the pelvis frame; it
  //! orients limits, hinges and the bend plane. Identity when unknown.
  Mat3 frame = Mat3::Identity();
  bool has_pole = false;   //!< bend the middle joints toward `pole` (analytic, seeding)
  Vec3 pole = Vec3::Zero();
  bool has_seed = false;   //!< start from `seed` (pose prior or previous frame) instead of the rest pose
  JointArray<Vec3> seed{};
  //! Measured positions of the chain's joints or markers, for solvers that use all visible
  //! markers (lsq) and for scoring; weight 0 = not visible.
  JointArray<Vec3> observed{};
  JointArray<double> weight{};
};

//! Per-frame output of one chain.
struct ChainResult {
  JointArray<Vec3> joints{};  //!< solved positions; joints[0] == targets.root
  SolveStatus status = SolveStatus::InvalidInput;
  int iterations = 0;
  double residual = 0.0;      //!< |tip - target| in metres after the solve
  double solve_us = 0.0;      //!< wall time of this solve in microseconds
};

}  // namespace legik
