#pragma once

// Turns a ChainConfig (config file + command line) and a trial's labels into what the leg models
// run: the marker set (auto-detected, a preset, or the explicit chains, resolved against the
// labels), the per-joint limits and the calibration window. Shared by `legik solve`/`bench`
// and legikd, so both read the chain schema the same way.

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "config/chain_config.hpp"
#include "config/resolve_chain.hpp"
#include "protocol/trial.hpp"
#include "solver/trial_runner.hpp"

namespace legik {

struct LegSetup {
  LegModelConfig model;
  std::string model_name;      //!< the model that runs: "thesis" | "tracked" (never "auto")
  std::string variant_name;    //!< its variant: "unconstrained" ... (never "auto")
  std::string model_note;      //!< why --model auto picked it (empty when the model was given)
  TrialRunOptions options;
  std::string markerset;       //!< the schema name of the set used ("plugin-gait", "explicit", ...)
  std::string markerset_note;  //!< what auto-detection picked and why (empty otherwise)
  std::array<std::vector<std::string>, 2> chain_labels;  //!< the point label of each chain joint
};

//! The preset name the leg models use for a schema marker-set name ("plugin-gait" -> "plug-in-gait").
[[nodiscard]] std::string preset_name(const std::string& schema_name);
//! The inverse ("plug-in-gait" -> "plugin-gait").
[[nodiscard]] std::string schema_markerset_name(const std::string& preset);
//! The calibration window a CalibrationSpec selects (Default and Trial: the model's auto window).
[[nodiscard]] CalibrationWindow calibration_window(const CalibrationSpec& spec);

//! `config` with model and variant "auto" replaced by what runs on a stream with these labels:
//! - a given variant (other than auto), explicit --joints-* chains or joint constraints mean the
//!   thesis model (they apply to it only);
//! - else --model auto is the tracked model when its markers (pelvis cluster, foot cluster and
//!   knee marker of both legs) are found in the labels, and the thesis model with the
//!   calibration prior otherwise (docs/accuracy.md: the most accurate each allows);
//! - variant auto under the thesis model is the prior when the model was chosen automatically,
//!   and the thesis's own default (unconstrained) when --model thesis was given.
//! Idempotent; `why` (may be null) gets a sentence naming the choice, empty when nothing was auto.
[[nodiscard]] ChainConfig resolve_model(const ChainConfig& config, std::span<const std::string> labels,
                                        std::string* why = nullptr);

//! The marker set `config` selects for the labels of `trial` (it may hold no frames), or nullopt
//! when it names no chains, "auto" finds no preset and the model is the thesis model (the caller
//! may then ask the user). Throws ConfigError (bad joint or constraint, with `origins` as path)
//! or std::invalid_argument (bad preset, one chain without the other, options that do not apply
//! to the model). `calibration_trial` goes into options (may be null).
[[nodiscard]] std::optional<LegSetup> make_leg_setup(const ChainConfig& config, const Trial& trial,
                                                     const Trial* calibration_trial,
                                                     const std::array<ChainOrigin, 2>& origins);

//! Why make_leg_setup returned nullopt: the auto-detection failure, for the message.
[[nodiscard]] std::string detection_failure(const ChainConfig& config, const Trial& trial);

}  // namespace legik
