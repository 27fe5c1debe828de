#pragma once

// Internal: the NAT_MODELDEF data-description layouts and the sSender/SERVERINFO layout, written
// once for both directions (see natnet_layout_frame.hpp).

#include <cstddef>
#include <cstdint>
#include <variant>

#include "protocol/natnet_layout_frame.hpp"
#include "protocol/natnet_model.hpp"
#include "protocol/natnet_types.hpp"

namespace legik::natnet::detail {

template <class Io, class V>
void name_list(Io& io, V& names, std::size_t cap) {
  io.count(names, 1, cap);
  elements(io, names, [&](auto& name) { io.cstr(name); });
}

template <class Io, class D>
void rigid_body_desc(Io& io, D& d, NatNetVersion v) {
  io.cstr(d.name);
  io.value(d.id);
  io.value(d.parent_id);
  io.vec3(d.offset);
  if (has(v, Feature::RbDescRotation)) io.quat(d.rotation);
  if (has(v, Feature::RbDescMarkers)) {
    const std::size_t n = io.count(d.marker_offsets, 16, kMaxMarkers);
    io.same_count(d.active_labels, n);
    vec3_list(io, d.marker_offsets);
    elements(io, d.active_labels, [&](auto& label) { io.value(label); });
    if (has(v, Feature::RbDescMarkerNames)) {
      io.same_count(d.marker_names, n);
      elements(io, d.marker_names, [&](auto& name) { io.cstr(name); });
    }
  }
}

template <class Io, class D>
void description_body(Io& io, D& d, NatNetVersion v) {
  using T = std::remove_const_t<D>;
  if constexpr (std::is_same_v<T, MarkerSetDesc>) {
    io.cstr(d.name);
    name_list(io, d.markers, kMaxMarkers);
  } else if constexpr (std::is_same_v<T, RigidBodyDesc>) {
    rigid_body_desc(io, d, v);
  } else if constexpr (std::is_same_v<T, SkeletonDesc>) {
    io.cstr(d.name);
    io.value(d.id);
    io.count(d.bones, 21, kMaxBones);
    elements(io, d.bones, [&](auto& bone) { rigid_body_desc(io, bone, v); });
  } else if constexpr (std::is_same_v<T, ForcePlateDesc>) {
    io.value(d.id);
    io.cstr(d.serial);
    io.value(d.width);
    io.value(d.length);
    io.vec3(d.origin);
    for (auto& c : d.calibration) io.value(c);
    for (auto& corner : d.corners) io.vec3(corner);
    io.value(d.plate_type);
    io.value(d.channel_data_type);
    name_list(io, d.channels, kMaxChannels);
  } else if constexpr (std::is_same_v<T, DeviceDesc>) {
    io.value(d.id);
    io.cstr(d.name);
    io.cstr(d.serial);
    io.value(d.device_type);
    io.value(d.channel_data_type);
    name_list(io, d.channels, kMaxChannels);
  } else if constexpr (std::is_same_v<T, CameraDesc>) {
    io.cstr(d.name);
    io.vec3(d.position);
    io.quat(d.orientation);
  } else {
    static_assert(std::is_same_v<T, AssetDesc>);
    io.cstr(d.name);
    io.value(d.asset_type);
    io.value(d.id);
    io.count(d.rigid_bodies, 21, kMaxRigidBodies);
    elements(io, d.rigid_bodies, [&](auto& rb) { rigid_body_desc(io, rb, v); });
    io.count(d.markers, 23, kMaxMarkers);
    elements(io, d.markers, [&](auto& m) {
      io.cstr(m.name);
      io.value(m.id);
      io.vec3(m.pos);
      io.value(m.size);
      io.value(m.params);
    });
  }
}

//! Makes `d` hold the alternative for wire type `type`; false for an unknown type.
inline bool emplace_description(DataDescription& d, std::int32_t type) {
  switch (type) {
    case 0: d.emplace<MarkerSetDesc>(); return true;
    case 1: d.emplace<RigidBodyDesc>(); return true;
    case 2: d.emplace<SkeletonDesc>(); return true;
    case 3: d.emplace<ForcePlateDesc>(); return true;
    case 4: d.emplace<DeviceDesc>(); return true;
    case 5: d.emplace<CameraDesc>(); return true;
    case 6: d.emplace<AssetDesc>(); return true;
    default: return false;
  }
}

inline void model_def(ReadIo& io, ModelDef& m, NatNetVersion v) {
  m.skipped_unknown = 0;
  const std::size_t n = io.count(m.descriptions, 4, kMaxModels);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n && io.ok(); ++i) {
    std::int32_t type = 0;
    io.value(type);
    const BlockMark mark = io.begin_block(has(v, Feature::ModelDefByteCounts));
    if (!io.ok()) break;
    DataDescription& d = m.descriptions[kept];
    if (!emplace_description(d, type)) {
      // Before 4.1 a description carries no length: nothing after it can be found.
      if (!mark.active) io.fail(NatNetError::UnknownDescription);
      io.skip_block(mark);
      ++m.skipped_unknown;
      continue;
    }
    std::visit([&](auto& body) { description_body(io, body, v); }, d);
    io.end_block(mark);
    if (io.ok()) ++kept;
  }
  m.descriptions.resize(kept);
}

inline void model_def(WriteIo& io, const ModelDef& m, NatNetVersion v) {
  io.count(m.descriptions, 4, kMaxModels);
  for (const auto& d : m.descriptions) {
    io.value(static_cast<std::int32_t>(d.index()));
    const BlockMark mark = io.begin_block(has(v, Feature::ModelDefByteCounts));
    std::visit([&](const auto& body) { description_body(io, body, v); }, d);
    io.end_block(mark);
  }
}

template <class Io, class S>
void sender(Io& io, S& s) {
  io.fixed_cstr(s.name, kSenderNameBytes);
  for (auto& b : s.app_version) io.value(b);
  for (auto& b : s.natnet_version) io.value(b);
}

template <class Io, class S>
void server_info_tail(Io& io, S& info) {
  io.value(info.high_res_clock_frequency);
  io.value(info.data_port);
  if constexpr (Io::kReading) {
    std::uint8_t multicast = 0;
    io.value(multicast);
    info.is_multicast = multicast != 0;
  } else {
    io.value(static_cast<std::uint8_t>(info.is_multicast ? 1 : 0));
  }
  for (auto& b : info.multicast_address) io.value(b);
}

}  // namespace legik::natnet::detail
