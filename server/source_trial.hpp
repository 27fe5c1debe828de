#pragma once

// The trial a replay-type source plays: a C3D/TRC file, or the bundled synthetic trial generated
// in memory (solver/synthetic_trial.hpp).

#include "protocol/trial.hpp"
#include "server/server_config.hpp"

namespace legik::server {

//! Loads or generates the source's trial. Throws FileError / std::invalid_argument naming the
//! file or the option.
[[nodiscard]] Trial make_source_trial(const SourceConfig& source);

}  // namespace legik::server
