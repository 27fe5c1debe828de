#include "server/stream_bones.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

namespace legik::server {
namespace {

BoneModel bone_model(const std::vector<ChainInfo>& chains, std::string_view output) {
  if (chains.size() != 2) {
    throw std::invalid_argument(
        fmt::format("{} output: needs the two leg chains, the stream has {}", output, chains.size()));
  }
  return BoneModel({leg_bone_joints(chains[0].roles), leg_bone_joints(chains[1].roles)});
}

}  // namespace

StreamBones::StreamBones(const std::vector<ChainInfo>& chains, const Mat3& to_bone_frame, std::string_view output)
    : model_(bone_model(chains, output)), to_bone_frame_(to_bone_frame) {}

const BoneFrame& StreamBones::update(const FrameRecord& frame) noexcept {
  std::array<LegChainPose, 2> legs;
  for (std::size_t leg = 0; leg < 2 && leg < frame.chains.size(); ++leg) {
    const ChainFrame& c = frame.chains[leg];
    const std::size_t n = std::min(c.joint_count, kMaxChainJoints);
    for (std::size_t j = 0; j < n; ++j) joints_[leg][j] = to_bone_frame_ * c.pos[j];
    legs[leg] = {std::span<const Vec3>(joints_[leg].data(), n), c.status != SolveStatus::InvalidInput};
  }
  model_.pose(legs, bones_);
  return bones_;
}

}  // namespace legik::server
