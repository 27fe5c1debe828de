#pragma once

// INTERIM: the shapes of solver/leg_result.hpp and solver/metrics.hpp (branch legmodels) until
// that branch is merged; deleted then. Only the types, no second implementation of the metrics.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "solver/solve_status.hpp"
#include "solver/types.hpp"

namespace legik::cli {

struct LegLayout {
  std::vector<std::string> joint_names;
  std::vector<double> segment_lengths;
  std::vector<std::string> point_names;
  std::vector<std::string> point_markers;
};

struct LegResult {
  std::size_t joint_count = 0;
  JointArray<Vec3> joints{};
  std::size_t point_count = 0;
  JointArray<Vec3> estimated{};
  JointArray<Vec3> measured{};
  SolveStatus status = SolveStatus::InvalidInput;
  int iterations = 0;
  double residual = 0.0;
  double solve_us = 0.0;
};

struct FrameResult {
  std::array<LegResult, 2> legs{};
  double solve_us = 0.0;
};

struct ErrorStats {
  std::size_t count = 0;
  double min = 0.0, max = 0.0, mean = 0.0, median = 0.0, std = 0.0, var = 0.0, rmse = 0.0;
  double p95 = 0.0, p99 = 0.0;
};

struct PointMetrics {
  std::string name;
  std::string marker;
  ErrorStats magnitude, abs_x, abs_y, abs_z;
};

struct SegmentMetrics {
  std::string name;
  double calibrated_length = 0.0;
  double max_abs_deviation = 0.0;
};

struct TrialMetrics {
  std::size_t first_evaluated_frame = 0;
  std::size_t frames_evaluated = 0;
  std::size_t leg_solves = 0, legs_converged = 0, legs_degraded = 0, legs_invalid = 0;
  std::vector<PointMetrics> points;
  std::vector<SegmentMetrics> segments;
  ErrorStats iterations, leg_solve_us, frame_solve_us;
};

}  // namespace legik::cli
