#pragma once

// The chain options `legik solve` and `legik bench` share: --config, --markerset, the thesis's
// --joints-* syntax and the calibration window. Parsing and merging only; no trial is read here.

#include <cstddef>
#include <array>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "config/chain_config.hpp"
#include "config/resolve_chain.hpp"

namespace legik::cli {

struct ChainOptions {
  std::string config_file;
  std::string markerset;
  std::string joints_left;
  std::string joints_right;
  std::string constraints_left;
  std::string constraints_right;
  std::optional<std::size_t> calibration_frames;
  std::optional<double> calibration_seconds;
  std::string calibration_trial;
};

//! Registers the shared options on `cmd`.
void add_chain_options(CLI::App& cmd, ChainOptions& options);

//! The config file (if any) with every given option applied over it. The --joints-* values are
//! parsed here (thesis syntax); errors throw ConfigError naming the option.
[[nodiscard]] ChainConfig make_chain_config(const ChainOptions& options);

//! Where each leg's joints and constraints came from, for messages: the option when given on
//! the command line, else "--config FILE /chains/<side>/...".
[[nodiscard]] std::array<ChainOrigin, 2> chain_origins(const ChainOptions& options);

//! True when the command line or the config names both chains explicitly.
[[nodiscard]] bool has_explicit_chains(const ChainConfig& config);

}  // namespace legik::cli
