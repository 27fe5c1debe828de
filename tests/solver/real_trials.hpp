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

//! The trials the real-trial suites (every algorithm x variant) run on in this build: all of them,
//! or under the sanitizers (-O0 + ASan, 50-100x slower) two of them from different labs and
//! marker sets (Plug-in Gait, BTK; the Zoo's gait lab): every code path, a third of the time.
//! The dev build runs them all.
inline std::vector<std::string> real_gait_trials_for_this_build() {
#ifdef LEGIK_SANITIZED_BUILD
  return {"btk/PiG/PiG_Motion3_FF.c3d", "bzoo/HC002D06.c3d"};
#else
  return real_gait_trials();
#endif
}

inline Trial load_c3d_trial(const std::filesystem::path& path) { return to_trial(read_c3d(path)); }

}  // namespace legik::test
