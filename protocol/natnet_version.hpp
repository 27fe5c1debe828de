#pragma once

// NatNetVersion and THE table of version conditions. Parser and encoder both walk the layout in
// protocol/natnet_layout.hpp, which asks only has(version, Feature): they cannot drift apart.

#include <array>
#include <compare>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace legik::natnet {

//! A stream (bitstream) version, major.minor. Build/revision never change the layout.
struct NatNetVersion {
  std::uint8_t major = 3;
  std::uint8_t minor = 0;
  friend constexpr auto operator<=>(const NatNetVersion&, const NatNetVersion&) = default;
  [[nodiscard]] std::string to_string() const;
  //! "M.m" or "M.m.b.r" (extra parts ignored); nullopt when malformed.
  [[nodiscard]] static std::optional<NatNetVersion> parse(std::string_view text);
};

inline constexpr NatNetVersion kOldestSupported{2, 0};
inline constexpr NatNetVersion kNewestLayout{4, 2};  //!< 4.3 / 4.4 use the 4.2 layout
inline constexpr NatNetVersion kNoEnd{255, 255};

//! True for versions whose layout we know: 2.0 ≤ v < 5.0.
[[nodiscard]] constexpr bool is_supported(NatNetVersion v) noexcept {
  return v >= kOldestSupported && v.major <= 4;
}

//! Every version-dependent piece of the wire layout.
enum class Feature : std::uint8_t {
  RbMarkerList,           //!< frame RB: i32 nM + nM × xyz
  RbMarkerIdsSizes,       //!< frame RB: nM × i32 id + nM × f32 size
  RbMeanError,            //!< frame RB: f32 mean error
  RbParams,               //!< frame RB: i16 params
  Skeletons,              //!< frame: skeletons block
  LabeledMarkers,         //!< frame: labeled markers block
  LabeledMarkerParams,    //!< labeled marker: i16 params
  LabeledMarkerResidual,  //!< labeled marker: f32 residual
  ForcePlates,            //!< frame: force plates block
  Devices,                //!< frame: devices block
  Latency,                //!< frame: f32 latency
  TimestampF32,           //!< frame: timestamp as f32
  TimestampF64,           //!< frame: timestamp as f64
  HiResStamps,            //!< frame: mid-exposure, data-received, transmit u64
  PrecisionStamps,        //!< frame: precision seconds + fraction u32
  FrameParams,            //!< frame: i16 params
  Assets,                 //!< frame: assets block
  FrameBlockByteCounts,   //!< frame: i32 byte count after each block count
  ModelDefByteCounts,     //!< model def: i32 byte count after each dataset type
  RbDescMarkers,          //!< RB description: marker offsets + active labels
  RbDescMarkerNames,      //!< RB description: marker names
  RbDescRotation,         //!< RB description: rotation offset quaternion
  ServerInfoConnection,   //!< server info: clock, data port, multicast (279 bytes)
};

//! Feature present for first ≤ v < end.
struct FeatureSpan {
  Feature feature;
  NatNetVersion first;
  NatNetVersion end;
};

inline constexpr std::array<FeatureSpan, 23> kFeatureTable{{
    {Feature::RbMarkerList, {0, 0}, {3, 0}},
    {Feature::RbMarkerIdsSizes, {2, 0}, {3, 0}},
    {Feature::RbMeanError, {2, 0}, kNoEnd},
    {Feature::RbParams, {2, 6}, kNoEnd},
    {Feature::Skeletons, {2, 1}, kNoEnd},
    {Feature::LabeledMarkers, {2, 3}, kNoEnd},
    {Feature::LabeledMarkerParams, {2, 6}, kNoEnd},
    {Feature::LabeledMarkerResidual, {3, 0}, kNoEnd},
    {Feature::ForcePlates, {2, 9}, kNoEnd},
    {Feature::Devices, {2, 11}, kNoEnd},
    {Feature::Latency, {0, 0}, {3, 0}},
    {Feature::TimestampF32, {2, 6}, {2, 7}},
    {Feature::TimestampF64, {2, 7}, kNoEnd},
    {Feature::HiResStamps, {3, 0}, kNoEnd},
    {Feature::PrecisionStamps, {4, 1}, kNoEnd},
    {Feature::FrameParams, {2, 6}, kNoEnd},
    {Feature::Assets, {4, 1}, kNoEnd},
    {Feature::FrameBlockByteCounts, {4, 1}, kNoEnd},
    {Feature::ModelDefByteCounts, {4, 1}, kNoEnd},
    {Feature::RbDescMarkers, {3, 0}, kNoEnd},
    {Feature::RbDescMarkerNames, {4, 0}, kNoEnd},
    {Feature::RbDescRotation, {4, 2}, kNoEnd},
    {Feature::ServerInfoConnection, {3, 0}, kNoEnd},
}};

//! Whether `feature` is part of the layout of stream version `v`.
[[nodiscard]] constexpr bool has(NatNetVersion v, Feature feature) noexcept {
  for (const auto& span : kFeatureTable) {
    if (span.feature == feature) return v >= span.first && v < span.end;
  }
  return false;
}

}  // namespace legik::natnet
