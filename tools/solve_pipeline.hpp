#pragma once

#include <string>

#include "config/chain_config.hpp"
#include "protocol/trial.hpp"
#include "tools/run_setup.hpp"
#include "tools/solved_trial.hpp"

namespace legik::cli {

//! Runs `setup` over `trial` (the leg models' run_trial) and packs the result for the writers.
//! `keep_frames` false keeps only the metrics (bench). Throws UsageError for a model that
//! cannot run on this trial (e.g. too few visible calibration frames).
[[nodiscard]] SolvedTrial solve_trial(const Trial& trial, const RunSetup& setup, const ChainConfig& config,
                                      bool keep_frames);

}  // namespace legik::cli
