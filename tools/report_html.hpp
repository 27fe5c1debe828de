#pragma once

#include <string>

#include "tools/solved_trial.hpp"

namespace legik::cli {

//! One self-contained HTML page (inline CSS and SVG, no scripts, no network) with the thesis's
//! figures for one run: per compared joint the error per frame (|delta| and |dx|, |dy|, |dz| in
//! cm), segment lengths per frame, and measured vs solved trajectories on the sagittal, coronal
//! and transverse planes. `run` must hold its frames.
[[nodiscard]] std::string report_html(const SolvedTrial& run);

}  // namespace legik::cli
