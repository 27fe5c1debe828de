#pragma once

#include <string>
#include <vector>

#include "protocol/c3d_file.hpp"
#include "tools/solved_trial.hpp"

namespace legik::cli {

//! The label of each new point, leg by leg, joint by joint: "<marker>_<algorithm>" (LKNE_fabrik)
//! for a joint with a marker, "<L|R>_<joint>_<algorithm>" for a joint centre (R_hip_lsq); then,
//! for a model whose compared points are not its joints (tracked), each compared marker as the
//! model estimates it, "<marker>_est_<algorithm>" (LKNE_est_fabrik: what its knee error measures).
//! A subject's prefix stays in front ("A:LKNE_fabrik").
[[nodiscard]] std::vector<std::string> solved_point_labels(const SolvedTrial& run);

//! Appends every solved chain joint of every frame to `file` as a new point (labels above),
//! invalid (residual -1) in frames where that leg was not solved.
void add_solved_points(C3dFile& file, const SolvedTrial& run);

}  // namespace legik::cli
