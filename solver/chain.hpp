#pragma once

#include <cstddef>
#include <limits>
#include <string>

#include "solver/solve_status.hpp"
#include "solver/types.hpp"

namespace legik {

//! Angle conventions (all solvers, constraints.hpp, forward_kinematics.hpp):
//! - The chain frame `ChainTargets::frame` has columns lateral L (left-to-right), forward F, up U.
//! - Segment i (joint i -> i+1) has direction d_i. Its reference direction r_i is the parent
//!   segment's direction d_{i-1}; for segment 0 it is the frame's down axis -U.
//! - The swing basis of a reference r: right R = L made perpendicular to r (normalised; when r is
//!   within 1e-6 rad of L, R = normalise(r x F)), and up V = R x r. For a leg hanging along -U,
//!   R = L and V = F, so "up" is a positive rotation about the lateral axis: it swings the segment
//!   forward (and, for a segment pointing forward, upward).
//! - The swing of d about r is the 2D vector s = theta * (d.R, d.V) / |(d.R, d.V)| with
//!   theta = angle(r, d) in [0, pi] (the azimuthal-equidistant map around r): s.x > 0 is "right",
//!   s.x < 0 "left", s.y > 0 "up", s.y < 0 "down". Angles >= 90 degrees are valid.
//! - Hinge joints bend in the plane spanned by r and V (axis R) with flexion psi, where
//!   d = cos(psi) r - sin(psi) V; psi > 0 moves the child backward, i.e. the knee's apex points to
//!   the frame's forward side. A hinge-valid direction has swing (0, -psi).

//! The thesis's per-joint limit (Table 2, Appendix A), constraining the segment that leaves the
//! joint. Ball joints: an irregular cone, one ellipse quarter per quadrant of the swing, with
//! semi-axes right_deg (s.x >= 0) / left_deg (s.x < 0) and up_deg (s.y >= 0) / down_deg (s.y < 0).
//! Hinge joints: flexion within [hinge_min_deg, hinge_max_deg] (the cone angles are unused).
struct JointLimit {
  bool active = false;
  double up_deg = 180.0;
  double down_deg = 180.0;
  double left_deg = 180.0;
  double right_deg = 180.0;
  double hinge_min_deg = 0.0;    //!< hinge only: flexion lower bound, -180..180
  double hinge_max_deg = 180.0;  //!< hinge only: flexion upper bound, hinge_min_deg..180
};

enum class JointKind {
  Ball,   ///< free, or the four-angle cone when its limit is active (hip, ankle)
  Hinge,  ///< always in its hinge plane bending toward the forward side (the knee); flexion range
          ///< from the limit when active, else [0, 180] degrees
};

//! The constant model of one chain (root -> ... -> tip): built and validated once, never per frame.
//! Joint 0 is the root (an input), joint joint_count-1 is the tip (the effector target).
struct Chain {
  std::string name;                           //!< e.g. "left", "right"
  std::size_t joint_count = 0;                //!< 2..kMaxChainJoints
  JointArray<double> lengths{};               //!< lengths[i] = |joint i+1 - joint i| in metres
  JointArray<JointLimit> limits{};            //!< limits[i] constrains segment i (joint i -> i+1)
  JointArray<JointKind> kinds{};              //!< kind of joint i (joint 0 = root)
  //! Rest (calibration) pose: unit segment directions in chain-frame coordinates (L, F, U), used
  //! to cold-start and re-seed the solvers. When false the solvers use a straight-bent pose:
  //! every segment along -U, bent 10 degrees at each hinge (apex forward).
  bool has_rest = false;
  JointArray<Vec3> rest_directions{};

  [[nodiscard]] std::size_t segment_count() const noexcept { return joint_count - 1; }
  [[nodiscard]] double reach() const noexcept;
  //! Throws std::invalid_argument naming the chain and the bad field.
  void validate() const;
  //! The same checks as validate() without throwing (the solvers' per-frame guard).
  [[nodiscard]] bool valid() const noexcept;
};

//! Per-frame inputs of one chain. Fixed-size: filling it allocates nothing.
struct ChainTargets {
  Vec3 root = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  //!< joint 0 position
  Vec3 tip = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());   //!< effector target
  //! Chain frame (columns: lateral = left-to-right, forward, up), e.g. the pelvis frame; it
  //! orients limits, hinges and the bend plane. Must be a rotation (orthonormal, det +1, within
  //! 1e-6); identity when unknown.
  Mat3 frame = Mat3::Identity();
  //! Bend direction (world, need not be unit) for the analytic two-bone solve: the knee lies in the
  //! plane through the root, the tip target and root + pole, on the pole's side. To bend toward a
  //! point P (e.g. a knee marker) pass P - root. Unused by the iterative solvers.
  bool has_pole = false;
  Vec3 pole = Vec3::Zero();
  bool has_seed = false;   //!< start from `seed` (pose prior or previous frame) instead of the rest pose
  JointArray<Vec3> seed{}; //!< joint positions; only the segment directions are used
  //! Measured positions of the chain's joints or markers, for solvers that use all visible
  //! markers (lsq) and for scoring; weight 0 (or a non-finite position) = not visible.
  JointArray<Vec3> observed{};
  JointArray<double> weight{};
};

//! Per-frame output of one chain.
struct ChainResult {
  JointArray<Vec3> joints{};  //!< solved positions; joints[0] == targets.root; NaN on InvalidInput
  SolveStatus status = SolveStatus::InvalidInput;
  int iterations = 0;
  double residual = 0.0;      //!< |tip - target| in metres after the solve (NaN on InvalidInput)
  double solve_us = 0.0;      //!< wall time of this solve in microseconds
};

}  // namespace legik
