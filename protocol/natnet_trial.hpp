#pragma once

// A Trial (C3D/TRC recording) as NatNet data, for the Motive emulator and its tests: one marker
// set carrying the trial's labels, plus labeled markers (model 1, marker index + 1).

#include <cstddef>
#include <span>
#include <string>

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

//! The inverse of the axis conversion (for checking what a client received).
[[nodiscard]] Vec3f convert_axes(const Marker& m, AxisConversion axes) noexcept;

}  // namespace legik::natnet
