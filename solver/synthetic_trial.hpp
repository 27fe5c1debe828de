#pragma once

// A synthetic lower-body trial: the forward kinematics of a joint-centre skeleton (pelvis, thighs,
// shanks, feet) driven by textbook gait joint-angle curves, with markers at anatomical offsets in
// the segment frames. It is the bundled sample (`legik synth`) and the ground truth of the solver
// tests: the true joint centres are extra points of the trial (LHJC LKJC LAJC LTJC + right).
//
// World frame: metres, Z up, X the walking direction, Y to the subject's left; the floor is z = 0.
// Segment frames share those axes in the neutral standing pose (x forward, y left, z up); the
// pelvis frame's origin is midway between the hip joint centres, the thigh's at the hip, the
// shank's at the knee and the foot's at the ankle joint centre.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/trial.hpp"
#include "solver/types.hpp"

namespace legik {

enum class MarkerSet {
  PluginGait,         ///< Vicon Plug-in Gait lower body: LASI RASI LPSI RPSI SACR LTHI LKNE ...
  OptitrackBaseline,  ///< Motive Baseline lower body, 20 markers: WaistLFront ... LToeTip
  Rizzoli,            ///< Rizzoli lower-body protocol (thesis Appendix B): LASIS ... LDP1 LME LMM LSM
  CastClusters,       ///< CAST-style segment clusters: L_ASIS SACRUM L_THIGH_1..4 L_SHANK_1..4 L_HEEL L_MT_1 L_MT_5
};

enum class Motion {
  Walk,  ///< 1.1 s stride, 60 % stance, double support, ~1.17 m/s
  Jog,   ///< 0.72 s stride, 38 % stance, two flight phases per stride, ~2.3 m/s
};

//! What make_synthetic_trial() generates. validate_synth_options() states the accepted ranges.
struct SynthOptions {
  MarkerSet marker_set = MarkerSet::PluginGait;
  Motion motion = Motion::Walk;
  double seconds = 10.0;     //!< trial duration; frame count = round(seconds * rate)
  double rate = 100.0;       //!< frames per second
  double noise_mm = 0.0;     //!< standard deviation of the Gaussian noise on each marker coordinate
  std::uint64_t seed = 1;    //!< seeds the std::mt19937_64 behind the noise
  double height_m = 1.75;    //!< subject height: every length scales with it
};

//! The true segment lengths (metres) between joint centres; constant in every frame.
struct SegmentLengths {
  double hip_width = 0.0;  //!< LHJC–RHJC
  double thigh = 0.0;      //!< HJC–KJC (0.245 H)
  double shank = 0.0;      //!< KJC–AJC (0.246 H)
  double foot = 0.0;       //!< AJC–TJC (ankle to the toe joint at the metatarsal heads)
};

//! Joint angles in degrees, each relative to the parent segment (flexion and dorsiflexion > 0).
struct JointAngles {
  double hip_flexion = 0.0;
  double hip_adduction = 0.0;
  double knee_flexion = 0.0;
  double ankle_dorsiflexion = 0.0;
};

enum class Segment { Pelvis, Thigh, Shank, Foot };
//! Which side a marker is on; Centre for pelvis markers on the midline (SACR).
enum class Side { Left, Right, Centre };

//! One marker of a marker set: rigidly attached to `segment` of `side` at `offset` (metres, in
//! the segment frame at height 1.75 m, already mirrored for the right side; scaled by H / 1.75
//! for other heights). Pelvis markers hang on the pelvis whatever their side.
struct MarkerDef {
  std::string label;
  Segment segment;
  Side side;
  Vec3 offset;
};

//! Segment lengths of a subject of this height (metres).
[[nodiscard]] SegmentLengths segment_lengths(double height_m) noexcept;

//! Stride duration (s) of a motion.
[[nodiscard]] double gait_cycle_seconds(Motion motion) noexcept;
//! Fraction of the stride a foot is on the ground (heel strike at phase 0, toe-off here).
[[nodiscard]] double stance_fraction(Motion motion) noexcept;
//! The textbook joint-angle curves at `phase` (stride cycles; 0 = heel strike of that leg).
//! The right leg is at phase t / T, the left half a cycle later.
[[nodiscard]] JointAngles gait_angles(Motion motion, double phase) noexcept;

//! The markers of a set in trial order (pelvis, left leg, right leg), with their attachments.
[[nodiscard]] std::vector<MarkerDef> marker_definitions(MarkerSet set);
//! Labels of the true joint-centre points appended after the markers.
[[nodiscard]] const std::vector<std::string>& joint_centre_labels();

[[nodiscard]] std::string_view to_string(MarkerSet set) noexcept;
[[nodiscard]] std::optional<MarkerSet> parse_marker_set(std::string_view name) noexcept;
[[nodiscard]] std::string_view to_string(Motion motion) noexcept;
[[nodiscard]] std::optional<Motion> parse_motion(std::string_view name) noexcept;

//! Throws std::invalid_argument naming the option and its range when `options` is out of range:
//! seconds in (0, 3600], rate in [1, 10000], at most 10^7 frames, noise_mm in [0, 100],
//! height_m in [1, 2.5].
void validate_synth_options(const SynthOptions& options);

//! The synthetic trial: labels = marker_definitions(set) then joint_centre_labels(), metres,
//! format "synthetic", units "m", first_frame 1. Bit-for-bit deterministic for given options.
//! Throws std::invalid_argument (see validate_synth_options).
[[nodiscard]] Trial make_synthetic_trial(const SynthOptions& options);

}  // namespace legik
