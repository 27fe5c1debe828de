#pragma once

// What `legik solve` and `legik bench` hand to their writers: one model × variant × algorithm run
// over one trial, frame by frame, plus the metrics over the frames after the calibration window.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "solver/leg_result.hpp"
#include "solver/metrics.hpp"
#include "solver/trial_runner.hpp"

namespace legik::cli {

struct SolvedTrial {
  std::string source;     //!< input file (for messages and the summary)
  std::string subject;    //!< the person (protocol/subjects.hpp): "" for a file of one unnamed subject
  std::string subject_prefix;  //!< its label prefix ("A:"), put back on the solved points' labels
  double rate = 0.0;      //!< frames per second
  std::size_t frame_count = 0;  //!< frames in the trial
  std::string markerset;  //!< the marker set used (auto-detection resolved)
  std::string markerset_note;  //!< why auto-detection picked it (empty when it was given)
  std::string model_note;      //!< why --model auto picked the model (empty when it was given)
  //! How calibration placed the joint centres no marker marks (cluster model: SCoRE / SARA or the
  //! regression fallback); empty for the other models.
  std::string calibration_note;
  std::string model;
  std::string variant;
  std::string algorithm;
  std::array<LegLayout, 2> layouts;   //!< [0] left, [1] right
  std::array<std::vector<std::string>, 2> chain_labels;  //!< the point label of each chain joint
  std::vector<FrameResult> frames;    //!< one per trial frame
  std::size_t first_evaluated_frame = 0;  //!< frames before it are the calibration window
  TrialMetrics metrics;
  SolveLoopTime loop;  //!< the frame loop alone: wall and CPU time
};

//! Frames after the calibration window in which both legs were solved.
[[nodiscard]] std::size_t frames_solved(const SolvedTrial& run);

inline constexpr std::array<const char*, 2> kLegNames{"left", "right"};

}  // namespace legik::cli
