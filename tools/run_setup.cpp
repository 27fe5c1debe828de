#include "tools/run_setup.hpp"

#include <stdexcept>

#include "config/config_error.hpp"
#include "tools/commands.hpp"

namespace legik::cli {

std::optional<RunSetup> make_run_setup(const ChainConfig& config, const Trial& trial, const Trial* calibration_trial,
                                       const std::array<ChainOrigin, 2>& origins) {
  try {
    return make_leg_setup(config, trial, calibration_trial, origins);
  } catch (const ConfigError& e) {
    throw UsageError(e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

}  // namespace legik::cli
