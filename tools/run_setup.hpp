#pragma once

// Turns a ChainConfig (config file + command line) and a loaded trial into what the leg models
// run: the marker set (auto-detected, a preset, or the explicit chains, resolved against the
// trial's labels), the per-joint limits and the calibration window.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "config/chain_config.hpp"
#include "config/resolve_chain.hpp"
#include "protocol/trial.hpp"
#include "solver/trial_runner.hpp"

namespace legik::cli {

struct RunSetup {
  LegModelConfig model;
  TrialRunOptions options;
  std::string markerset;       //!< the CLI name of the set used ("plugin-gait", "explicit", ...)
  std::string markerset_note;  //!< what auto-detection picked and why (empty otherwise)
  std::array<std::vector<std::string>, 2> chain_labels;  //!< the point label of each chain joint
};

//! The preset name the leg models use for a CLI marker-set name ("plugin-gait" -> "plug-in-gait").
[[nodiscard]] std::string preset_name(const std::string& cli_name);
//! The inverse ("plug-in-gait" -> "plugin-gait").
[[nodiscard]] std::string cli_markerset_name(const std::string& preset);

//! The marker set `config` selects for `trial`, or nullopt when it names no chains, "auto" finds
//! no preset and the model is the thesis model (the caller may then ask the user). Throws
//! UsageError for a bad joint, constraint or preset, prefixed with `origins` (where each leg's
//! chain came from: the option or the config's JSON path).
[[nodiscard]] std::optional<RunSetup> make_run_setup(const ChainConfig& config, const Trial& trial,
                                                     const Trial* calibration_trial,
                                                     const std::array<ChainOrigin, 2>& origins);

//! Why make_run_setup returned nullopt: the auto-detection failure, for the message.
[[nodiscard]] std::string detection_failure(const ChainConfig& config, const Trial& trial);

}  // namespace legik::cli
