#pragma once

// NAT_MODELDEF: the data descriptions (marker sets, rigid bodies, skeletons, force plates,
// devices, cameras, assets). The variant index equals the wire type id.

#include <array>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "protocol/natnet_frame.hpp"

namespace legik::natnet {

struct MarkerSetDesc {
  std::string name;
  std::vector<std::string> markers;
  friend bool operator==(const MarkerSetDesc&, const MarkerSetDesc&) = default;
};

struct RigidBodyDesc {
  std::string name;
  std::int32_t id = 0;
  std::int32_t parent_id = -1;
  Vec3f offset;                              //!< relative to the parent
  Quatf rotation;                            //!< v4.2+
  std::vector<Vec3f> marker_offsets;         //!< RB-local, v3.0+
  std::vector<std::int32_t> active_labels;   //!< same count, v3.0+ (0 = none)
  std::vector<std::string> marker_names;     //!< same count, v4.0+
  friend bool operator==(const RigidBodyDesc&, const RigidBodyDesc&) = default;
};

struct SkeletonDesc {
  std::string name;
  std::int32_t id = 0;
  std::vector<RigidBodyDesc> bones;
  friend bool operator==(const SkeletonDesc&, const SkeletonDesc&) = default;
};

struct ForcePlateDesc {
  std::int32_t id = 0;
  std::string serial;
  float width = 0.0F;
  float length = 0.0F;
  Vec3f origin;
  std::array<float, 144> calibration{};  //!< 12 × 12, row by row
  std::array<Vec3f, 4> corners{};        //!< world coordinates
  std::int32_t plate_type = 0;
  std::int32_t channel_data_type = 0;
  std::vector<std::string> channels;
  friend bool operator==(const ForcePlateDesc&, const ForcePlateDesc&) = default;
};

struct DeviceDesc {
  std::int32_t id = 0;
  std::string name;
  std::string serial;
  std::int32_t device_type = 0;
  std::int32_t channel_data_type = 0;
  std::vector<std::string> channels;
  friend bool operator==(const DeviceDesc&, const DeviceDesc&) = default;
};

struct CameraDesc {
  std::string name;
  Vec3f position;
  Quatf orientation;
  friend bool operator==(const CameraDesc&, const CameraDesc&) = default;
};

struct AssetMarkerDesc {
  std::string name;
  std::int32_t id = 0;
  Vec3f pos;
  float size = 0.0F;
  std::int16_t params = 0;
  friend bool operator==(const AssetMarkerDesc&, const AssetMarkerDesc&) = default;
};

struct AssetDesc {
  std::string name;
  std::int32_t asset_type = 1;  //!< 1 = trained markerset
  std::int32_t id = 0;
  std::vector<RigidBodyDesc> rigid_bodies;
  std::vector<AssetMarkerDesc> markers;
  friend bool operator==(const AssetDesc&, const AssetDesc&) = default;
};

//! One dataset; index() is the wire type (0 marker set … 6 asset).
using DataDescription = std::variant<MarkerSetDesc, RigidBodyDesc, SkeletonDesc, ForcePlateDesc,
                                     DeviceDesc, CameraDesc, AssetDesc>;

struct ModelDef {
  std::vector<DataDescription> descriptions;
  std::int32_t skipped_unknown = 0;  //!< v4.1+: datasets of unknown type skipped by byte count
  friend bool operator==(const ModelDef&, const ModelDef&) = default;
};

}  // namespace legik::natnet
