#include "solver/trial_runner.hpp"

#include <algorithm>

namespace legik {

TrialRun run_trial(const Trial& trial, const LegModelConfig& config,
                   const TrialRunOptions& options) {
  LegTracker tracker(config, trial.labels);
  TrialRun run;
  run.config = config;
  run.marker_set = tracker.marker_set_description();
  const bool separate = options.calibration_trial != nullptr;
  run.calibration = tracker.calibrate(separate ? *options.calibration_trial : trial, options.window);
  run.layouts = tracker.layouts();
  const std::size_t first = separate ? 0 : run.calibration.window_end;
  std::vector<FrameResult> frames(trial.frame_count);
  // The window's own frames are solved too (so the output has every frame), but never scored.
  const std::size_t report_every = std::max<std::size_t>(1, trial.frame_count / 100);
  for (std::size_t f = 0; f < trial.frame_count; ++f) {
    tracker.solve(trial.frame(f), frames[f]);
    if (options.progress && (f + 1) % report_every == 0) options.progress(f + 1, trial.frame_count);
  }
  if (options.progress) options.progress(trial.frame_count, trial.frame_count);
  run.metrics = compute_trial_metrics(run.layouts, frames, first);
  if (options.keep_frames) run.frames = std::move(frames);
  return run;
}

}  // namespace legik
