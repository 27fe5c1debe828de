#pragma once

// The 21-bone humanoid skeleton legikd serves as a NatNet server (docs/avatar-outputs.md): the
// bone model's legs (solver/bone_model.hpp) live, torso, head and arms a static rest pose on the
// Hips, so that humanoid retargeters (OptiTrack's Unity plugin builds a Unity avatar from it)
// accept it. Bones and ids are Motive's (1 Hip ... 21 RToe, parent 0 = root), names
// `<skeleton>_<bone>` in Motive, FBX or BVH convention. Axes are Motive's and the bone frame's:
// right-handed, +Y up, metres, rest pose facing +Z. No I/O.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/marker.hpp"
#include "protocol/natnet_model.hpp"
#include "protocol/natnet_trial.hpp"
#include "solver/bone_model.hpp"

namespace legik::server {

//! `SetProperty,,Bone Naming Convention,0|1|2` (the Unity plugin's values).
enum class BoneNaming : std::uint8_t { Motive = 0, Fbx = 1, Bvh = 2 };
//! `SetProperty,,Skeleton Coordinates,true|false`: true = local (each bone under its parent).
enum class SkeletonCoordinates : std::uint8_t { Local, Global };

//! "motive" | "fbx" | "bvh" (config), or "0" | "1" | "2" (the command); nullopt otherwise.
[[nodiscard]] std::optional<BoneNaming> parse_bone_naming(std::string_view text) noexcept;
[[nodiscard]] std::string_view to_string(BoneNaming naming) noexcept;
//! "local" | "global" (config), or "true" | "false" (the command); nullopt otherwise.
[[nodiscard]] std::optional<SkeletonCoordinates> parse_skeleton_coordinates(std::string_view text) noexcept;
[[nodiscard]] std::string_view to_string(SkeletonCoordinates coordinates) noexcept;

inline constexpr std::size_t kHumanoidBones = 21;

//! One bone of the humanoid, in Motive's order (its id is its index + 1).
struct HumanoidBone {
  std::array<std::string_view, 3> names;  //!< Motive, FBX, BVH (without the skeleton prefix)
  std::int32_t parent_id = 0;             //!< 0 = root
  std::optional<Bone> leg;                //!< the bone model's bone, for the live bones
  Vec3 rest_offset = Vec3::Zero();        //!< static bones: offset from the parent for a 1.75 m subject
};

[[nodiscard]] const std::array<HumanoidBone, kHumanoidBones>& humanoid_bones() noexcept;

//! A text command of the NatNet server output that changes the skeleton.
struct SkeletonCommand {
  std::optional<BoneNaming> naming;
  std::optional<SkeletonCoordinates> coordinates;
};
//! `SetProperty,,Bone Naming Convention,N` / `SetProperty,,Skeleton Coordinates,true|false`
//! (fields trimmed of spaces); nullopt for any other command.
[[nodiscard]] std::optional<SkeletonCommand> parse_skeleton_command(std::string_view command);

class NatNetSkeleton {
 public:
  NatNetSkeleton(std::string name, std::int32_t id) : name_(std::move(name)), id_(id) {}

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] std::int32_t id() const noexcept { return id_; }
  [[nodiscard]] BoneNaming naming() const noexcept { return naming_; }
  [[nodiscard]] SkeletonCoordinates coordinates() const noexcept { return coordinates_; }
  void set_naming(BoneNaming n) noexcept { naming_ = n; }
  void set_coordinates(SkeletonCoordinates c) noexcept { coordinates_ = c; }

  //! "<skeleton>_<bone>" for bone id `id` (1..21) in the current naming.
  [[nodiscard]] std::string bone_name(std::int32_t id) const;
  //! Offsets from the parent in the rest pose: the legs' from the first frame whose leg bones
  //! are all tracked (a rigid segment's local position is its calibrated rest offset), until then
  //! a 1.75 m subject's; the static bones' scaled to the Hips' height. Returns true when the
  //! offsets changed (once: the description is then new).
  bool learn_rest(const BoneFrame& bones) noexcept;
  [[nodiscard]] bool rest_learned() const noexcept { return learned_; }
  [[nodiscard]] const std::array<Vec3, kHumanoidBones>& rest_offsets() const noexcept { return offsets_; }

  //! The skeleton description (type 2): 21 bones, parents first, no markers.
  [[nodiscard]] natnet::SkeletonDesc description() const;
  //! The skeleton's frame data: bone ids `id << 16 | bone`, poses local (Hip: world) or global
  //! per coordinates(); bit 0 of params (tracking valid) set only on tracked leg bones and on the
  //! static bones while the Hips are tracked. An untracked bone is sent at the origin with the
  //! identity rotation and the bit cleared. Reuses `out`'s capacity.
  void fill(const BoneFrame& bones, natnet::SkeletonData& out) const;

 private:
  std::string name_;
  std::int32_t id_ = 1;
  BoneNaming naming_ = BoneNaming::Motive;
  SkeletonCoordinates coordinates_ = SkeletonCoordinates::Local;
  std::array<Vec3, kHumanoidBones> offsets_ = default_offsets();
  bool learned_ = false;

  [[nodiscard]] static std::array<Vec3, kHumanoidBones> default_offsets() noexcept;
};

//! The MODELDEF of the NatNet output: the source's marker set (`set_name`, its labels in
//! order) and the skeletons (one per subject), in order.
[[nodiscard]] natnet::ModelDef natnet_output_model_def(const std::string& set_name,
                                                       const std::vector<std::string>& labels,
                                                       std::span<const NatNetSkeleton> skeletons);
[[nodiscard]] inline natnet::ModelDef natnet_output_model_def(const std::string& set_name,
                                                              const std::vector<std::string>& labels,
                                                              const NatNetSkeleton& skeleton) {
  return natnet_output_model_def(set_name, labels, std::span<const NatNetSkeleton>(&skeleton, 1));
}

}  // namespace legik::server
