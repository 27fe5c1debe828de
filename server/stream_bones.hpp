#pragma once

// The bone model (solver/bone_model.hpp) fed from published frames: what every avatar output
// (VMC, the NatNet server) poses its bones from. Turns each frame's chains into the bone frame
// (right-handed, +Y up, metres) and poses the bones. io_context thread only.

#include <array>
#include <string_view>
#include <vector>

#include "server/stream_types.hpp"
#include "solver/bone_model.hpp"

namespace legik::server {

class StreamBones {
 public:
  //! `chains` are the stream's (their roles give the bones); throws std::invalid_argument naming
  //! `output` when they are not two legs with a knee. `to_bone_frame` turns the published
  //! positions (output axes) into the bone frame.
  StreamBones(const std::vector<ChainInfo>& chains, const Mat3& to_bone_frame, std::string_view output);

  //! Poses every bone from `frame` (a chain is solved unless its status is InvalidInput). Never
  //! allocates.
  const BoneFrame& update(const FrameRecord& frame) noexcept;
  [[nodiscard]] const BoneFrame& bones() const noexcept { return bones_; }
  [[nodiscard]] const BoneModel& model() const noexcept { return model_; }

 private:
  BoneModel model_;
  Mat3 to_bone_frame_;
  std::array<JointArray<Vec3>, 2> joints_{};
  BoneFrame bones_{};
};

}  // namespace legik::server
