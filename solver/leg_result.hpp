#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "solver/solve_status.hpp"
#include "solver/types.hpp"

namespace legik {

//! What one leg of a leg model outputs, fixed at setup/calibration: the solved chain's joints (in
//! order, with the calibrated segment lengths between them) and the points that are compared
//! with measured markers (e.g. "knee", "heel" or "knee_marker").
struct LegLayout {
  std::vector<std::string> joint_names;   //!< chain joints, root -> tip
  std::vector<double> segment_lengths;    //!< metres, joint i -> i+1, from calibration
  std::vector<std::string> point_names;   //!< compared points
  std::vector<std::string> point_markers; //!< the measured marker label of each compared point
};

//! One leg's result for one frame. Fixed-size: filling it allocates nothing.
struct LegResult {
  std::size_t joint_count = 0;
  JointArray<Vec3> joints{};     //!< solved chain joints, world frame, metres
  std::size_t point_count = 0;
  JointArray<Vec3> estimated{};  //!< the model's estimate of each compared point
  JointArray<Vec3> measured{};   //!< the measured marker of each point; NaN = not seen this frame
  SolveStatus status = SolveStatus::InvalidInput;
  int iterations = 0;
  double residual = 0.0;         //!< metres: |tip - target| of the chain solve
  double solve_us = 0.0;         //!< this leg's IK solve alone
  //! Models whose segment lengths change per frame (the thesis prior's per-frame lengths): the
  //! lengths (joint i -> i+1, metres) the solve kept this frame, in the first length_count
  //! entries; 0 = the layout's calibrated lengths.
  std::size_t length_count = 0;
  JointArray<double> lengths{};
};

//! Both legs for one frame. solve_us covers the whole per-frame call (fits, prior, both solves).
struct FrameResult {
  std::array<LegResult, 2> legs{};
  double solve_us = 0.0;
};

}  // namespace legik
