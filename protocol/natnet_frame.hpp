#pragma once

// NAT_FRAMEOFDATA as a reusable value: parse_frame() overwrites a Frame in place and its vectors
// keep their capacity, so a steady stream parses without allocating after the first frames.

#include <cstdint>
#include <string>
#include <vector>

namespace legik::natnet {

struct Vec3f {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  friend bool operator==(const Vec3f&, const Vec3f&) = default;
};

struct Quatf {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  float w = 1.0F;
  friend bool operator==(const Quatf&, const Quatf&) = default;
};

//! Positional marker data of one named marker set (names come from the MODELDEF).
struct MarkerSetData {
  std::string name;
  std::vector<Vec3f> markers;
  friend bool operator==(const MarkerSetData&, const MarkerSetData&) = default;
};

//! A rigid body (also a skeleton bone and an asset's rigid body).
struct RigidBodyData {
  std::int32_t id = 0;
  Vec3f pos;
  Quatf quat;
  std::vector<Vec3f> markers;              //!< v < 3.0 only
  std::vector<std::int32_t> marker_ids;    //!< 2.0 ≤ v < 3.0, same count as markers
  std::vector<float> marker_sizes;         //!< 2.0 ≤ v < 3.0, same count as markers
  float mean_error = 0.0F;                 //!< metres
  std::int16_t params = 0;                 //!< bit 0: tracking valid (v2.6+)
  [[nodiscard]] bool tracking_valid() const noexcept { return (params & 0x01) != 0; }
  friend bool operator==(const RigidBodyData&, const RigidBodyData&) = default;
};

struct SkeletonData {
  std::int32_t id = 0;
  std::vector<RigidBodyData> bones;
  friend bool operator==(const SkeletonData&, const SkeletonData&) = default;
};

//! A labeled marker; the id packs model (high 16 bits) and marker (low 16 bits).
struct LabeledMarker {
  std::uint32_t id = 0;
  Vec3f pos;
  float size = 0.0F;      //!< metres
  std::int16_t params = 0;
  float residual = 0.0F;  //!< metres (v3.0+)
  [[nodiscard]] std::uint32_t model_id() const noexcept { return id >> 16; }
  [[nodiscard]] std::uint32_t marker_id() const noexcept { return id & 0xFFFFU; }
  friend bool operator==(const LabeledMarker&, const LabeledMarker&) = default;
};

//! A trained markerset (v4.1+).
struct AssetData {
  std::int32_t id = 0;
  std::vector<RigidBodyData> rigid_bodies;
  std::vector<LabeledMarker> markers;
  friend bool operator==(const AssetData&, const AssetData&) = default;
};

struct AnalogChannel {
  std::vector<float> samples;  //!< one value per analog sub-frame
  friend bool operator==(const AnalogChannel&, const AnalogChannel&) = default;
};

//! A force plate or another analog device.
struct AnalogData {
  std::int32_t id = 0;
  std::vector<AnalogChannel> channels;
  friend bool operator==(const AnalogData&, const AnalogData&) = default;
};

//! Frame params bits.
inline constexpr std::int16_t kFrameRecording = 0x01;
inline constexpr std::int16_t kFrameModelsChanged = 0x02;
inline constexpr std::int16_t kFrameEditMode = 0x04;
inline constexpr std::int16_t kFrameBitstreamChanged = 0x08;

//! One NAT_FRAMEOFDATA. Fields absent in the stream's version stay zero/empty.
struct Frame {
  std::int32_t frame_number = 0;
  std::vector<MarkerSetData> marker_sets;
  std::vector<Vec3f> other_markers;
  std::vector<RigidBodyData> rigid_bodies;
  std::vector<SkeletonData> skeletons;      //!< v2.1+
  std::vector<AssetData> assets;            //!< v4.1+
  std::vector<LabeledMarker> labeled_markers;  //!< v2.3+
  std::vector<AnalogData> force_plates;     //!< v2.9+
  std::vector<AnalogData> devices;          //!< v2.11+
  float latency = 0.0F;                     //!< v < 3.0
  std::uint32_t timecode = 0;
  std::uint32_t timecode_subframe = 0;
  double timestamp = 0.0;                   //!< seconds since Motive start (f32 in 2.6, v2.6+)
  std::uint64_t camera_mid_exposure = 0;    //!< server ticks (v3.0+)
  std::uint64_t camera_data_received = 0;
  std::uint64_t transmit = 0;
  std::uint32_t precision_seconds = 0;      //!< v4.1+
  std::uint32_t precision_fraction = 0;
  std::int16_t params = 0;                  //!< kFrame* bits (v2.6+)
  friend bool operator==(const Frame&, const Frame&) = default;
};

}  // namespace legik::natnet
