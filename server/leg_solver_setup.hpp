#pragma once

// Builds the FrameSolver for a stream from the chain schema (the same keys as
// `legik solve --config`) and a trial to calibrate from.

#include <memory>
#include <string>

#include "config/chain_config.hpp"
#include "protocol/trial.hpp"
#include "server/frame_solver.hpp"

namespace legik::server {

//! Throws ConfigError / std::invalid_argument naming the bad option or the missing label.
//! `description` receives the marker set used and why.
[[nodiscard]] std::unique_ptr<FrameSolver> make_leg_solver(const ChainConfig& chains,
                                                           const Trial& trial,
                                                           std::string& description);

}  // namespace legik::server
