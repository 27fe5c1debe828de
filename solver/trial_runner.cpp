#include "solver/trial_runner.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <stdexcept>
#include <string>

namespace legik {
namespace {

double thread_cpu_seconds() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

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
  const auto wall_start = std::chrono::steady_clock::now();
  const double cpu_start = thread_cpu_seconds();
  for (std::size_t f = 0; f < trial.frame_count; ++f) {
    tracker.solve(trial.frame(f), frames[f]);
    if (options.progress && (f + 1) % report_every == 0) options.progress(f + 1, trial.frame_count);
  }
  run.loop = {trial.frame_count,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count(),
              thread_cpu_seconds() - cpu_start};
  if (options.progress) options.progress(trial.frame_count, trial.frame_count);
  run.metrics = compute_trial_metrics(run.layouts, frames, first);
  if (options.keep_frames) run.frames = std::move(frames);
  return run;
}

void keep_fastest(std::vector<FrameResult>& into, const std::vector<FrameResult>& again) {
  if (into.size() != again.size()) {
    throw std::invalid_argument("keep_fastest: " + std::to_string(into.size()) + " frames against " +
                                std::to_string(again.size()));
  }
  for (std::size_t f = 0; f < into.size(); ++f) {
    into[f].solve_us = std::min(into[f].solve_us, again[f].solve_us);
    for (std::size_t leg = 0; leg < into[f].legs.size(); ++leg) {
      into[f].legs[leg].solve_us = std::min(into[f].legs[leg].solve_us, again[f].legs[leg].solve_us);
    }
  }
}

}  // namespace legik
