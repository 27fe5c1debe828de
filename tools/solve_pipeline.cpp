#include "tools/solve_pipeline.hpp"

#include <stdexcept>
#include <utility>

#include "tools/commands.hpp"

namespace legik::cli {

SolvedTrial solve_trial(const Trial& trial, const RunSetup& setup, const ChainConfig& config, bool keep_frames,
                        std::function<void(std::size_t, std::size_t)> progress) {
  TrialRunOptions options = setup.options;
  options.keep_frames = keep_frames;
  options.progress = std::move(progress);
  TrialRun run;
  try {
    run = run_trial(trial, setup.model, options);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    throw UsageError(what.find(trial.source) == std::string::npos ? trial.source + ": " + what : what);
  }
  SolvedTrial out;
  out.source = trial.source;
  out.rate = trial.rate;
  out.frame_count = trial.frame_count;
  out.markerset = setup.markerset;
  out.markerset_note = setup.markerset_note;
  out.model_note = setup.model_note;
  out.calibration_note = run.calibration.note;
  out.model = setup.model_name.empty() ? config.model : setup.model_name;
  out.variant = setup.variant_name.empty() ? config.variant : setup.variant_name;
  out.algorithm = config.algorithm;
  out.layouts = run.layouts;
  out.chain_labels = setup.chain_labels;
  out.frames = std::move(run.frames);
  out.first_evaluated_frame = run.metrics.first_evaluated_frame;
  out.metrics = std::move(run.metrics);
  out.loop = run.loop;
  return out;
}

}  // namespace legik::cli
