#pragma once

// A Trial (C3D/TRC recording) as NatNet data, for the Motive emulator and its tests: one marker
// set carrying the trial's labels, plus labeled markers (model 1, marker index + 1); or, for a
// recording of several named subjects, one marker set per subject as Motive streams its assets.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "protocol/natnet_types.hpp"
#include "protocol/trial.hpp"

namespace legik::natnet {

//! How trial positions are turned before streaming.
enum class AxisConversion {
  None,     //!< the file's own axes
  ZUpToYUp, //!< (x, y, z) → (x, z, −y): a Z-up file streamed Y-up (Motive's default)
  YUpToZUp, //!< (x, y, z) → (x, −z, y): a Y-up file streamed Z-up
};

inline constexpr std::int32_t kTrialModelId = 1;

//! The MODELDEF of a trial: one marker set named `set_name` with the trial's labels, in order.
[[nodiscard]] ModelDef trial_model_def(const Trial& trial, const std::string& set_name);

//! Fills `frame` (reusing its capacity) with trial frame `k` (< frame_count): the marker set holds
//! every label (missing markers as NaN), labeled markers only the valid ones. Frame number,
//! timestamp and stamps are left to the caller.
void trial_frame(const Trial& trial, std::size_t k, const std::string& set_name,
                 AxisConversion axes, Frame& frame);

//! The same for one frame's markers (indexed as the labels), e.g. a live source's: what legikd's
//! NatNet output passes through. Clears every other block of `frame` too, except the skeletons
//! (which the caller fills, reusing their capacity).
void marker_frame(std::span<const Marker> markers, const std::string& set_name, AxisConversion axes,
                  Frame& frame);

//! One subject of a trial as a Motive marker set: named after the subject, its markers named
//! without the subject prefix (as Motive names an asset's markers).
struct SubjectMarkerSet {
  std::string name;
  std::vector<std::string> markers;  //!< labels without the subject prefix
  std::vector<std::size_t> points;   //!< the trial point of each marker
};

//! The named subjects of `trial` (find_subjects) as marker sets, in the order of the trial's
//! labels; empty when no subject is named (an unprefixed single-subject file). Points without a
//! subject prefix in a file that has prefixed ones belong to no set.
[[nodiscard]] std::vector<SubjectMarkerSet> subject_marker_sets(const Trial& trial);

//! How a subject's set is streamed at some moment.
enum class SetState : std::uint8_t {
  Absent,    //!< not in the MODELDEF nor in frames (the asset does not exist yet)
  Occluded,  //!< in both, every marker not seen: at the origin and not in the labeled list
  Visible,   //!< the trial's markers
};

//! The MODELDEF of the sets whose state is not Absent, in order, then Motive's "all" set with
//! their markers named "Set_Marker". `states` is indexed as `sets`.
[[nodiscard]] ModelDef subject_model_def(std::span<const SubjectMarkerSet> sets,
                                         std::span<const SetState> states);

//! Fills `frame` (reusing its capacity) with trial frame `k` as those sets plus "all": a marker
//! the trial lacks is NaN in its slot (as trial_frame); labeled markers carry model id = set
//! index + 1, marker id = position in the set + 1. Frame number, timestamp and stamps are left to
//! the caller.
void subject_frame(const Trial& trial, std::size_t k, std::span<const SubjectMarkerSet> sets,
                   std::span<const SetState> states, AxisConversion axes, Frame& frame);

//! Motive's set of every labeled marker (a client takes no labels from it).
inline constexpr const char* kAllMarkerSet = "all";

//! The inverse of the axis conversion (for checking what a client received).
[[nodiscard]] Vec3f convert_axes(const Marker& m, AxisConversion axes) noexcept;

}  // namespace legik::natnet
