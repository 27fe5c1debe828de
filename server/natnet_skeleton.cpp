#include "server/natnet_skeleton.hpp"

#include <algorithm>
#include <cctype>

namespace legik::server {
namespace {

namespace nn = natnet;

// The subject the default offsets describe: 1.75 m tall, Hips 0.99 m above the ground. Left is
// +X (the rest pose faces +Z in a right-handed Y-up frame).
constexpr double kDefaultHipsHeight = 0.99;
constexpr double kAnkleHeight = 0.08;  // ankle above the ground: the Hips' height beyond the legs

const std::array<HumanoidBone, kHumanoidBones> kBones{{
    {{"Hip", "Hips", "Hips"}, 0, Bone::Hips, {0.0, kDefaultHipsHeight, 0.0}},
    {{"Ab", "Spine", "Chest"}, 1, std::nullopt, {0.0, 0.09, 0.0}},
    {{"Chest", "Spine1", "Chest2"}, 2, std::nullopt, {0.0, 0.20, 0.0}},
    {{"Neck", "Neck", "Neck"}, 3, std::nullopt, {0.0, 0.23, 0.0}},
    {{"Head", "Head", "Head"}, 4, std::nullopt, {0.0, 0.10, 0.0}},
    {{"LShoulder", "LeftShoulder", "LeftCollar"}, 3, std::nullopt, {0.04, 0.18, 0.0}},
    {{"LUArm", "LeftArm", "LeftShoulder"}, 6, std::nullopt, {0.14, 0.0, 0.0}},
    {{"LFArm", "LeftForeArm", "LeftElbow"}, 7, std::nullopt, {0.28, 0.0, 0.0}},
    {{"LHand", "LeftHand", "LeftWrist"}, 8, std::nullopt, {0.25, 0.0, 0.0}},
    {{"RShoulder", "RightShoulder", "RightCollar"}, 3, std::nullopt, {-0.04, 0.18, 0.0}},
    {{"RUArm", "RightArm", "RightShoulder"}, 10, std::nullopt, {-0.14, 0.0, 0.0}},
    {{"RFArm", "RightForeArm", "RightElbow"}, 11, std::nullopt, {-0.28, 0.0, 0.0}},
    {{"RHand", "RightHand", "RightWrist"}, 12, std::nullopt, {-0.25, 0.0, 0.0}},
    {{"LThigh", "LeftUpLeg", "LeftHip"}, 1, Bone::LeftUpperLeg, {0.09, -0.06, 0.0}},
    {{"LShin", "LeftLeg", "LeftKnee"}, 14, Bone::LeftLowerLeg, {0.0, -0.43, 0.0}},
    {{"LFoot", "LeftFoot", "LeftAnkle"}, 15, Bone::LeftFoot, {0.0, -0.42, 0.0}},
    {{"RThigh", "RightUpLeg", "RightHip"}, 1, Bone::RightUpperLeg, {-0.09, -0.06, 0.0}},
    {{"RShin", "RightLeg", "RightKnee"}, 17, Bone::RightLowerLeg, {0.0, -0.43, 0.0}},
    {{"RFoot", "RightFoot", "RightAnkle"}, 18, Bone::RightFoot, {0.0, -0.42, 0.0}},
    {{"LToe", "LeftToeBase", "LeftToe"}, 16, Bone::LeftToes, {0.0, -0.06, 0.14}},
    {{"RToe", "RightToeBase", "RightToe"}, 19, Bone::RightToes, {0.0, -0.06, 0.14}},
}};

constexpr std::size_t kHip = 0;
constexpr std::size_t kLThigh = 13, kLShin = 14, kLFoot = 15;

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

nn::Vec3f to_f(const Vec3& v) noexcept {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

nn::Quatf to_f(const Quat& q) noexcept {
  return {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
          static_cast<float>(q.w())};
}

// The Hips' height above the ground given the left leg's offsets (thigh, shank, foot).
double hips_height(const std::array<Vec3, kHumanoidBones>& o) noexcept {
  return -(o[kLThigh].y() + o[kLShin].y() + o[kLFoot].y()) + kAnkleHeight;
}

// Sets the Hip's offset and scales the static bones to the legs' Hips height.
void fit_static_bones(std::array<Vec3, kHumanoidBones>& o) noexcept {
  const double h = hips_height(o);
  const double scale = std::clamp(h / kDefaultHipsHeight, 0.5, 1.5);
  for (std::size_t i = 0; i < kHumanoidBones; ++i) {
    if (!kBones[i].leg) o[i] = kBones[i].rest_offset * scale;
  }
  o[kHip] = {0.0, h, 0.0};
}

}  // namespace

std::optional<BoneNaming> parse_bone_naming(std::string_view text) noexcept {
  if (text == "motive" || text == "0") return BoneNaming::Motive;
  if (text == "fbx" || text == "1") return BoneNaming::Fbx;
  if (text == "bvh" || text == "2") return BoneNaming::Bvh;
  return std::nullopt;
}

std::string_view to_string(BoneNaming naming) noexcept {
  switch (naming) {
    case BoneNaming::Fbx: return "fbx";
    case BoneNaming::Bvh: return "bvh";
    case BoneNaming::Motive: break;
  }
  return "motive";
}

std::optional<SkeletonCoordinates> parse_skeleton_coordinates(std::string_view text) noexcept {
  if (text == "local" || text == "true") return SkeletonCoordinates::Local;
  if (text == "global" || text == "false") return SkeletonCoordinates::Global;
  return std::nullopt;
}

std::string_view to_string(SkeletonCoordinates coordinates) noexcept {
  return coordinates == SkeletonCoordinates::Local ? "local" : "global";
}

const std::array<HumanoidBone, kHumanoidBones>& humanoid_bones() noexcept { return kBones; }

std::optional<SkeletonCommand> parse_skeleton_command(std::string_view command) {
  std::array<std::string_view, 4> fields;
  std::size_t n = 0;
  while (n < fields.size()) {
    const auto comma = command.find(',');
    fields[n++] = trim(command.substr(0, comma));
    if (comma == std::string_view::npos) break;
    command.remove_prefix(comma + 1);
  }
  if (n != 4 || fields[0] != "SetProperty") return std::nullopt;
  SkeletonCommand c;
  if (fields[2] == "Bone Naming Convention") c.naming = parse_bone_naming(fields[3]);
  if (fields[2] == "Skeleton Coordinates") c.coordinates = parse_skeleton_coordinates(fields[3]);
  if (!c.naming && !c.coordinates) return std::nullopt;
  return c;
}

std::array<Vec3, kHumanoidBones> NatNetSkeleton::default_offsets() noexcept {
  std::array<Vec3, kHumanoidBones> o{};
  for (std::size_t i = 0; i < kHumanoidBones; ++i) o[i] = kBones[i].rest_offset;
  fit_static_bones(o);
  return o;
}

std::string NatNetSkeleton::bone_name(std::int32_t id) const {
  const auto& names = kBones.at(static_cast<std::size_t>(id - 1)).names;
  return name_ + "_" + std::string(names[static_cast<std::size_t>(naming_)]);
}

bool NatNetSkeleton::learn_rest(const BoneFrame& bones) noexcept {
  if (learned_) return false;
  const auto local = [&](Bone b) { return bones[static_cast<std::size_t>(b)].local_tracked; };
  for (Bone b : {Bone::LeftUpperLeg, Bone::LeftLowerLeg, Bone::LeftFoot, Bone::RightUpperLeg,
                 Bone::RightLowerLeg, Bone::RightFoot}) {
    if (!local(b)) return false;
  }
  for (std::size_t i = 0; i < kHumanoidBones; ++i) {
    const auto leg = kBones[i].leg;
    if (leg && *leg != Bone::Hips && local(*leg)) offsets_[i] = bones[static_cast<std::size_t>(*leg)].local_pos;
  }
  fit_static_bones(offsets_);
  learned_ = true;
  return true;
}

nn::SkeletonDesc NatNetSkeleton::description() const {
  nn::SkeletonDesc d;
  d.name = name_;
  d.id = id_;
  d.bones.resize(kHumanoidBones);
  for (std::size_t i = 0; i < kHumanoidBones; ++i) {
    nn::RigidBodyDesc& b = d.bones[i];
    b.id = static_cast<std::int32_t>(i + 1);
    b.name = bone_name(b.id);
    b.parent_id = kBones[i].parent_id;
    b.offset = to_f(offsets_[i]);
  }
  return d;
}

void NatNetSkeleton::fill(const BoneFrame& bones, nn::SkeletonData& out) const {
  out.id = id_;
  out.bones.resize(kHumanoidBones);
  const bool local = coordinates_ == SkeletonCoordinates::Local;
  const bool hips = bones[static_cast<std::size_t>(Bone::Hips)].tracked;
  std::array<Vec3, kHumanoidBones> world_pos{};
  std::array<Quat, kHumanoidBones> world_rot{};
  for (std::size_t i = 0; i < kHumanoidBones; ++i) {
    const HumanoidBone& h = kBones[i];
    bool tracked = false;
    Vec3 pos = Vec3::Zero();
    Quat rot = Quat::Identity();
    if (h.leg) {
      const BonePose& p = bones[static_cast<std::size_t>(*h.leg)];
      tracked = local && *h.leg != Bone::Hips ? p.local_tracked : p.tracked;
      world_pos[i] = p.pos;
      world_rot[i] = p.rot;
      if (tracked) {
        pos = local ? p.local_pos : p.pos;
        rot = local ? p.local_rot : p.rot;
      }
    } else {
      // Static: identity under its parent, carried by the Hips.
      const auto parent = static_cast<std::size_t>(h.parent_id - 1);
      tracked = hips;
      world_rot[i] = world_rot[parent];
      world_pos[i] = world_pos[parent] + world_rot[parent] * offsets_[i];
      if (local) {
        pos = offsets_[i];
      } else if (tracked) {
        pos = world_pos[i];
        rot = world_rot[i];
      }
    }
    nn::RigidBodyData& b = out.bones[i];
    b.id = (id_ << 16) | static_cast<std::int32_t>(i + 1);
    b.pos = to_f(pos);
    b.quat = to_f(rot);
    b.markers.clear();
    b.marker_ids.clear();
    b.marker_sizes.clear();
    b.mean_error = 0.0F;
    b.params = tracked ? std::int16_t{1} : std::int16_t{0};
  }
}

nn::ModelDef natnet_output_model_def(const std::string& set_name, const std::vector<std::string>& labels,
                                     std::span<const NatNetSkeleton> skeletons) {
  nn::ModelDef model;
  model.descriptions.emplace_back(nn::MarkerSetDesc{set_name, labels});
  for (const NatNetSkeleton& s : skeletons) model.descriptions.emplace_back(s.description());
  return model;
}

}  // namespace legik::server
