#pragma once

#include <functional>

#include <string>
#include <vector>

#include "protocol/trial.hpp"
#include "solver/leg_model.hpp"
#include "solver/metrics.hpp"

namespace legik {

struct TrialRunOptions {
  CalibrationWindow window{};
  //! Calibrate from this trial instead (e.g. a static or separate calibration trial); every frame
  //! of the solved trial is then evaluated. Not owned; may be null.
  const Trial* calibration_trial = nullptr;
  bool keep_frames = true;  //!< false: metrics only (frames stays empty)
  //! Called with (frames solved, frame count) about every 1 % of the trial and once at the end;
  //! e.g. a progress bar. Never called from inside a per-frame solve. May be empty.
  std::function<void(std::size_t, std::size_t)> progress{};
};

//! Time of the frame loop of run_trial (every frame solved once, calibration window included):
//! wall clock and this thread's CPU time (the CPU time leaves out preemption by other processes).
struct SolveLoopTime {
  std::size_t frames = 0;
  double wall_s = 0.0;
  double cpu_s = 0.0;
};

//! One model × variant × algorithm over a whole trial.
struct TrialRun {
  LegModelConfig config;
  std::string marker_set;            //!< which set was used and why
  CalibrationSummary calibration;
  std::array<LegLayout, 2> layouts;
  std::vector<FrameResult> frames;   //!< one per trial frame (when keep_frames)
  TrialMetrics metrics;              //!< frames after the calibration window only
  SolveLoopTime loop;                //!< the frame loop alone (no calibration, no metrics)
};

//! Builds a LegTracker for `trial`'s labels, calibrates it (window of `trial`, or
//! options.calibration_trial), solves every frame and computes the metrics on the frames after
//! the calibration window (all frames with a separate calibration trial). Throws
//! std::invalid_argument on bad config or unusable calibration data.
[[nodiscard]] TrialRun run_trial(const Trial& trial, const LegModelConfig& config,
                                 const TrialRunOptions& options = {});

//! Keeps, per frame, the shorter solve time of `into` and `again` (the frame's and each leg's).
//! Two runs of one trial with one setup do the same work per frame (each run starts afresh), so
//! the minimum over repeats drops the time a frame spent preempted or on cold caches; the
//! results themselves are equal. Throws std::invalid_argument when the frame counts differ.
void keep_fastest(std::vector<FrameResult>& into, const std::vector<FrameResult>& again);

}  // namespace legik
