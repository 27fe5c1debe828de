#pragma once

// The CLI's view of config/leg_setup.hpp: the same setup, with every error as a UsageError.

#include <array>
#include <optional>
#include <string>

#include "config/leg_setup.hpp"

namespace legik::cli {

using RunSetup = LegSetup;

//! make_leg_setup() with ConfigError / std::invalid_argument turned into UsageError.
[[nodiscard]] std::optional<RunSetup> make_run_setup(const ChainConfig& config, const Trial& trial,
                                                     const Trial* calibration_trial,
                                                     const std::array<ChainOrigin, 2>& origins);

using legik::detection_failure;

}  // namespace legik::cli
