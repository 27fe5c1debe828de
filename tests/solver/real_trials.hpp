#pragma once

// The shared real gait trials the accuracy tests run on, and a loader (C3D via the protocol
// library).

#include <filesystem>
#include <string>
#include <vector>

#include "protocol/c3d_file.hpp"
#include "protocol/trial.hpp"

namespace legik::test {

//! Paths under <data>/c3d of the real gait trials the accuracy targets are measured on.
inline const std::vector<std::string>& real_gait_trials() {
  static const std::vector<std::string> trials{
      "btk/PiG/PiG_Motion-FlatFoot-Full.c3d",
      "btk/PiG/PiG_Motion3_FF.c3d",
      "osim/walking2.c3d",
      "pycgm/Movement_trial.c3d",
      "bzoo/HC002D06.c3d",
      "c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d",
  };
  return trials;
}

inline Trial load_c3d_trial(const std::filesystem::path& path) { return to_trial(read_c3d(path)); }

}  // namespace legik::test
