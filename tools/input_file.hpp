#pragma once

#include <filesystem>

#include "protocol/c3d_file.hpp"
#include "protocol/trial.hpp"

namespace legik::cli {

//! An input recording both as the solver sees it (Trial, metres) and as the output C3D starts
//! from: the file itself for a C3D input (every point, analog channel and parameter kept), a
//! fresh C3D of the trial for a TRC input.
struct InputFile {
  Trial trial;
  C3dFile c3d;
};

//! Reads a C3D or TRC file, chosen by content. Throws FileError naming the file.
[[nodiscard]] InputFile load_input(const std::filesystem::path& path);

//! The `legik solve -t` sample: sample/synthetic_walk.c3d next to the executable or one level
//! up (the build tree's layout), else the configured build tree's copy. Throws UsageError when neither exists.
[[nodiscard]] std::filesystem::path sample_trial_path();

}  // namespace legik::cli
