#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "solver/leg_result.hpp"

namespace legik {

//! The thesis's statistics of one sample set (metres for errors, counts for iterations, µs for
//! times). All zero when count == 0.
struct ErrorStats {
  std::size_t count = 0;
  double min = 0.0;
  double max = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;   //!< population standard deviation
  double var = 0.0;   //!< population variance
  double rmse = 0.0;  //!< sqrt(mean of squares)
  double p95 = 0.0;   //!< 95th percentile (linear interpolation)
  double p99 = 0.0;   //!< 99th percentile (linear interpolation)
};

//! Stats of `values` (reordered in place).
[[nodiscard]] ErrorStats compute_stats(std::span<double> values);

//! Error of one compared point (e.g. "left.knee") over the evaluated frames.
struct PointMetrics {
  std::string name;       //!< "<side>.<point>", e.g. "left.knee"
  std::string marker;     //!< the measured marker's label
  ErrorStats magnitude;   //!< |estimated - measured|
  ErrorStats abs_x;       //!< |dx|, world frame
  ErrorStats abs_y;
  ErrorStats abs_z;
};

//! Length of one solved segment against the length the model gave it over the evaluated frames:
//! the calibrated length, or the frame's own where the model sets lengths per frame
//! (LegResult::length_count).
struct SegmentMetrics {
  std::string name;                //!< "<side>.<joint>-<joint>"
  double calibrated_length = 0.0;  //!< metres
  double max_abs_deviation = 0.0;  //!< metres: max |L - L_model| over every solved frame
  double min_model_length = 0.0;   //!< metres: the shortest L_model of a solved frame (L_cal if none)
  double max_model_length = 0.0;   //!< metres: the longest
};

//! Metrics over a trial. Every figure covers frames [first_evaluated_frame, frame_count) only,
//! i.e. the frames AFTER the calibration window; frames whose leg status is InvalidInput add no
//! error or length samples (they are counted in legs_invalid).
struct TrialMetrics {
  std::size_t first_evaluated_frame = 0;
  std::size_t frames_evaluated = 0;        //!< frames after the calibration window
  std::size_t leg_solves = 0;              //!< legs × frames evaluated
  std::size_t legs_converged = 0;
  std::size_t legs_degraded = 0;
  std::size_t legs_invalid = 0;            //!< missing input: no pose produced
  std::vector<PointMetrics> points;
  std::vector<SegmentMetrics> segments;
  ErrorStats iterations;                   //!< per leg solve
  ErrorStats leg_solve_us;                 //!< per leg solve, µs
  ErrorStats frame_solve_us;               //!< whole per-frame call (both legs), µs
  //! The point metrics named `name` ("left.knee"); nullptr when absent.
  [[nodiscard]] const PointMetrics* point(const std::string& name) const noexcept;
  //! Mean of the magnitude means of every point whose name ends in ".<point>" (both legs).
  [[nodiscard]] double mean_error(const std::string& point) const noexcept;
  //! Largest max magnitude of the points ending in ".<point>".
  [[nodiscard]] double max_error(const std::string& point) const noexcept;
  //! Largest p95 magnitude of the points ending in ".<point>".
  [[nodiscard]] double p95_error(const std::string& point) const noexcept;
  //! Largest segment deviation of all segments, metres.
  [[nodiscard]] double max_segment_deviation() const noexcept;
  //! Largest |L_model - L_cal| of all segments, metres (0 for fixed-length models).
  [[nodiscard]] double max_model_length_change() const noexcept;
};

//! Metrics of `frames` (one per trial frame) for a model with these per-leg layouts; frames
//! before `first_evaluated_frame` are ignored.
[[nodiscard]] TrialMetrics compute_trial_metrics(const std::array<LegLayout, 2>& layouts,
                                                 std::span<const FrameResult> frames,
                                                 std::size_t first_evaluated_frame);

}  // namespace legik
