#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "config/chain_config.hpp"
#include "protocol/trial.hpp"
#include "tools/run_setup.hpp"
#include "tools/solved_trial.hpp"

namespace legik::cli {

//! Runs `setup` over `trial` (the leg models' run_trial) and packs the result for the writers.
//! `keep_frames` false keeps only the metrics (bench). Throws UsageError for a model that
//! cannot run on this trial (e.g. too few visible calibration frames). `progress` (may be empty)
//! is called with (frames solved, frame count) as the solve goes on.
[[nodiscard]] SolvedTrial solve_trial(const Trial& trial, const RunSetup& setup, const ChainConfig& config,
                                      bool keep_frames,
                                      std::function<void(std::size_t, std::size_t)> progress = {});

}  // namespace legik::cli
