#pragma once

// The output's axes (docs/stream-protocol.md "Axes"): by default the stream keeps the source's
// axes; `outputs.up` converts every published position to "+y" or "+z" up, once, in the
// pipeline. Also the per-joint segment orientations (`quat_xyzw`) computed from the published
// joint positions.

#include <optional>
#include <string_view>
#include <vector>

#include "server/stream_types.hpp"
#include "solver/types.hpp"

namespace legik::server {

enum class UpAxis { Y, Z };

//! "+y" or "+z"; nullopt for anything else.
[[nodiscard]] std::optional<UpAxis> parse_up_axis(std::string_view text) noexcept;
[[nodiscard]] std::string_view to_string(UpAxis up) noexcept;

//! The proper rotation taking `from` axes to `to` axes: identity when equal, Z-up -> Y-up is
//! (x, y, z) -> (x, z, -y), Y-up -> Z-up is (x, y, z) -> (x, -z, y) (as natnet-sim --up-axis).
[[nodiscard]] Mat3 up_rotation(UpAxis from, UpAxis to) noexcept;

//! Rotates every joint position and measured marker of `chains` by `r` (NaN stays missing).
void rotate_positions(const Mat3& r, std::vector<ChainFrame>& chains) noexcept;

//! Fills `chain.quat` from `chain.pos`: the orientation of the segment that starts at joint j
//! (j -> j+1) as a rotation from local to output axes whose local +y runs along the segment,
//! local +x is the chain's bend axis (the normal of the first bend from the root that is not
//! straight, (p1 - p0) x (p2 - p1)) made perpendicular to the segment, and z = x × y. NaN (sent
//! as null) for the tip joint, for a chain that is not solved, and for a chain with no bend.
void fill_segment_orientations(ChainFrame& chain) noexcept;

}  // namespace legik::server
