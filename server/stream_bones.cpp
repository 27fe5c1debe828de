#include "server/stream_bones.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

namespace legik::server {
namespace {

BoneModel bone_model(const std::vector<ChainInfo>& chains, const SubjectChains& subject, std::string_view output) {
  if (subject.count != 2 || subject.first + 2 > chains.size()) {
    if (subject.name.empty()) {
      throw std::invalid_argument(
          fmt::format("{} output: needs the two leg chains, the stream has {}", output, subject.count));
    }
    throw std::invalid_argument(fmt::format("{} output: subject \"{}\" needs the two leg chains, it has {}", output,
                                            subject.name, subject.count));
  }
  return BoneModel({leg_bone_joints(chains[subject.first].roles), leg_bone_joints(chains[subject.first + 1].roles)});
}

SubjectChains first_subject(const std::vector<ChainInfo>& chains) {
  const std::vector<SubjectChains> subjects = subjects_of(chains);
  return subjects.empty() ? SubjectChains{} : subjects.front();
}

}  // namespace

std::vector<SubjectChains> subjects_of(const std::vector<ChainInfo>& chains) {
  std::vector<SubjectChains> out;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    if (out.empty() || out.back().name != chains[c].subject) {
      out.push_back({chains[c].subject, c, 0});
    }
    ++out.back().count;
  }
  return out;
}

const SubjectChains* find_subject(const std::vector<SubjectChains>& subjects, std::string_view name) noexcept {
  const auto it = std::find_if(subjects.begin(), subjects.end(), [&](const SubjectChains& s) { return s.name == name; });
  return it == subjects.end() ? nullptr : &*it;
}

std::string subject_list(const std::vector<SubjectChains>& subjects) {
  std::string out;
  for (const SubjectChains& s : subjects) {
    if (!out.empty()) out += ", ";
    out += s.name.empty() ? std::string("(unnamed)") : s.name;
  }
  return out.empty() ? std::string("none") : out;
}

StreamBones::StreamBones(const std::vector<ChainInfo>& chains, const SubjectChains& subject,
                         const Mat3& to_bone_frame, std::string_view output)
    : model_(bone_model(chains, subject, output)), to_bone_frame_(to_bone_frame), first_(subject.first) {}

StreamBones::StreamBones(const std::vector<ChainInfo>& chains, const Mat3& to_bone_frame, std::string_view output)
    : StreamBones(chains, first_subject(chains), to_bone_frame, output) {}

const BoneFrame& StreamBones::update(const FrameRecord& frame) noexcept {
  std::array<LegChainPose, 2> legs;
  for (std::size_t leg = 0; leg < 2 && first_ + leg < frame.chains.size(); ++leg) {
    const ChainFrame& c = frame.chains[first_ + leg];
    const std::size_t n = std::min(c.joint_count, kMaxChainJoints);
    for (std::size_t j = 0; j < n; ++j) joints_[leg][j] = to_bone_frame_ * c.pos[j];
    legs[leg] = {std::span<const Vec3>(joints_[leg].data(), n), c.status != SolveStatus::InvalidInput};
  }
  model_.pose(legs, bones_);
  return bones_;
}

}  // namespace legik::server
