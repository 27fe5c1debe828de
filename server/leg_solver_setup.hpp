#pragma once

// Builds the FrameSolver for a stream from the chain schema (the same keys as
// `legik solve --config`, read by config/leg_setup.hpp): marker set, explicit chains, per-joint
// constraints and calibration (the stream's own trial, a separate calibration trial, or live).

#include <map>
#include <memory>
#include <string>

#include "config/chain_config.hpp"
#include "protocol/trial.hpp"
#include "server/frame_solver.hpp"
#include "server/leg_tracker_solver.hpp"
#include "server/subject_solver.hpp"

namespace legik::server {

//! `stream` gives the labels (and, without `live`, the frames to calibrate from). With
//! `calibration.trial` set that file calibrates; else with `live` the solver calibrates from the
//! stream's first fully visible frames (`calibration.seconds` / `frames` override live's).
//! Throws ConfigError / std::invalid_argument / FileError naming the bad option, the missing
//! label or the file. `description` receives the marker set used and why.
//! The deadline of one leg solve for a per-frame budget (receive -> solved) of `budget_us`: the two
//! leg solves share half of it, the rest is left to the marker fits, the prior and publishing.
[[nodiscard]] constexpr double leg_solve_deadline_us(double budget_us) noexcept {
  return budget_us > 0.0 ? budget_us / 4.0 : 0.0;
}

[[nodiscard]] std::unique_ptr<FrameSolver> make_leg_solver(const ChainConfig& chains,
                                                           const Trial& stream,
                                                           const LiveCalibration* live,
                                                           std::string& description);

//! The model each subject was resolved to (by name): what a later rebuild of the subject keeps.
using ResolvedModels = std::map<std::string, ChainConfig>;

//! The factory of one subject's solver: `--model auto` resolved from the subject's own labels
//! (logged with the subject's name), then make_leg_solver over its trial; live calibration from the
//! stream when `live` is non-null. With `resolved`, a subject found there keeps its model and takes
//! only `chains`' algorithm and variant (an algorithm switch), and a new one is added to it.
//! `live` and `resolved` must outlive the factory.
//! `own`: the chain keys of the subjects the config lists (by name), used instead of `chains` for
//! them.
[[nodiscard]] SubjectSolverFactory leg_solver_factory(ChainConfig chains, const LiveCalibration* live,
                                                      ResolvedModels* resolved = nullptr,
                                                      std::map<std::string, ChainConfig> own = {});

}  // namespace legik::server
