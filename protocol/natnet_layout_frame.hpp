#pragma once

// Internal: the NAT_FRAMEOFDATA layout, written once for both directions. `io` is a
// detail::ReadIo (fields are filled) or a detail::WriteIo (fields are written); every
// version condition is a has(v, Feature) lookup in the one table of protocol/natnet_version.hpp.

#include <cstddef>
#include <cstdint>

#include "protocol/natnet_frame.hpp"
#include "protocol/natnet_io.hpp"
#include "protocol/natnet_version.hpp"

namespace legik::natnet::detail {

inline constexpr std::size_t kMaxMarkers = 16000;  // the 4.x sample's limit for RB markers
inline constexpr std::size_t kMaxRigidBodies = 1000;
inline constexpr std::size_t kMaxBones = 200;
inline constexpr std::size_t kMaxModels = 2000;  // marker sets, skeletons, assets, plates, devices
inline constexpr std::size_t kMaxChannels = 32;
inline constexpr std::size_t kMaxSubframes = 30;

//! Runs fn on each element; stops at the first error and keeps only the complete elements.
template <class Io, class V, class Fn>
void elements(Io& io, V& vec, Fn&& fn) {
  std::size_t done = 0;
  for (auto& element : vec) {
    fn(element);
    if (!io.ok()) break;
    ++done;
  }
  io.trim(vec, done);
}

template <class Io, class V>
void vec3_list(Io& io, V& list) {
  elements(io, list, [&](auto& p) { io.vec3(p); });
}

template <class Io, class Rb>
void rigid_body(Io& io, Rb& rb, NatNetVersion v) {
  if constexpr (Io::kReading) {
    if (!has(v, Feature::RbMarkerList)) rb.markers.clear();
    if (!has(v, Feature::RbMarkerIdsSizes)) {
      rb.marker_ids.clear();
      rb.marker_sizes.clear();
    }
    rb.mean_error = 0.0F;
    rb.params = 0;
  }
  io.value(rb.id);
  io.vec3(rb.pos);
  io.quat(rb.quat);
  if (has(v, Feature::RbMarkerList)) {
    const std::size_t n = io.count(rb.markers, 12, kMaxMarkers);
    vec3_list(io, rb.markers);
    if (has(v, Feature::RbMarkerIdsSizes)) {
      io.same_count(rb.marker_ids, n);
      io.same_count(rb.marker_sizes, n);
      elements(io, rb.marker_ids, [&](auto& id) { io.value(id); });
      elements(io, rb.marker_sizes, [&](auto& size) { io.value(size); });
    }
  }
  if (has(v, Feature::RbMeanError)) io.value(rb.mean_error);
  if (has(v, Feature::RbParams)) io.value(rb.params);
}

template <class Io, class M>
void labeled_marker(Io& io, M& m, NatNetVersion v) {
  if constexpr (Io::kReading) {
    m.params = 0;
    m.residual = 0.0F;
  }
  io.value(m.id);
  io.vec3(m.pos);
  io.value(m.size);
  if (has(v, Feature::LabeledMarkerParams)) io.value(m.params);
  if (has(v, Feature::LabeledMarkerResidual)) io.value(m.residual);
}

template <class Io, class A>
void analog(Io& io, A& a) {
  io.value(a.id);
  io.count(a.channels, 4, kMaxChannels);
  elements(io, a.channels, [&](auto& channel) {
    io.count(channel.samples, 4, kMaxSubframes);
    elements(io, channel.samples, [&](auto& s) { io.value(s); });
  });
}

//! `count + (4.1+) byte count` around a list of elements.
template <class Io, class V, class Fn>
void block(Io& io, V& vec, std::size_t min_bytes, std::size_t cap, NatNetVersion v, Fn&& fn) {
  io.count(vec, min_bytes, cap);
  const BlockMark mark = io.begin_block(has(v, Feature::FrameBlockByteCounts));
  elements(io, vec, fn);
  io.end_block(mark);
}

template <class Io, class F>
void frame_blocks(Io& io, F& f, NatNetVersion v) {
  block(io, f.marker_sets, 5, kMaxModels, v, [&](auto& set) {
    io.cstr(set.name);
    io.count(set.markers, 12, kMaxMarkers);
    vec3_list(io, set.markers);
  });
  block(io, f.other_markers, 12, kMaxMarkers, v, [&](auto& p) { io.vec3(p); });
  block(io, f.rigid_bodies, 32, kMaxRigidBodies, v, [&](auto& rb) { rigid_body(io, rb, v); });
  if (has(v, Feature::Skeletons)) {
    block(io, f.skeletons, 8, kMaxModels, v, [&](auto& sk) {
      io.value(sk.id);
      io.count(sk.bones, 32, kMaxBones);
      elements(io, sk.bones, [&](auto& bone) { rigid_body(io, bone, v); });
    });
  }
  if (has(v, Feature::Assets)) {
    block(io, f.assets, 12, kMaxModels, v, [&](auto& asset) {
      io.value(asset.id);
      io.count(asset.rigid_bodies, 38, kMaxRigidBodies);
      elements(io, asset.rigid_bodies, [&](auto& rb) { rigid_body(io, rb, v); });
      io.count(asset.markers, 26, kMaxMarkers);
      elements(io, asset.markers, [&](auto& m) { labeled_marker(io, m, v); });
    });
  }
  if (has(v, Feature::LabeledMarkers)) {
    block(io, f.labeled_markers, 20, kMaxMarkers, v,
          [&](auto& m) { labeled_marker(io, m, v); });
  }
  if (has(v, Feature::ForcePlates)) {
    block(io, f.force_plates, 8, kMaxModels, v, [&](auto& a) { analog(io, a); });
  }
  if (has(v, Feature::Devices)) {
    block(io, f.devices, 8, kMaxModels, v, [&](auto& a) { analog(io, a); });
  }
}

template <class Io, class F>
void frame_tail(Io& io, F& f, NatNetVersion v) {
  if (has(v, Feature::Latency)) io.value(f.latency);
  io.value(f.timecode);
  io.value(f.timecode_subframe);
  if (has(v, Feature::TimestampF32)) {
    if constexpr (Io::kReading) {
      float ts = 0.0F;
      io.value(ts);
      f.timestamp = static_cast<double>(ts);
    } else {
      io.value(static_cast<float>(f.timestamp));
    }
  } else if (has(v, Feature::TimestampF64)) {
    io.value(f.timestamp);
  }
  if (has(v, Feature::HiResStamps)) {
    io.value(f.camera_mid_exposure);
    io.value(f.camera_data_received);
    io.value(f.transmit);
  }
  if (has(v, Feature::PrecisionStamps)) {
    io.value(f.precision_seconds);
    io.value(f.precision_fraction);
  }
  if (has(v, Feature::FrameParams)) io.value(f.params);
  std::int32_t end_of_data = 0;
  io.value(end_of_data);
  if constexpr (Io::kReading) {
    if (io.ok() && end_of_data != 0) io.soft(NatNetError::BadEndOfData);
  }
}

//! Frame fields that a version does not carry are reset so a reused Frame holds no stale data.
template <class F>
void reset_absent(F& f, NatNetVersion v) {
  if (!has(v, Feature::Skeletons)) f.skeletons.clear();
  if (!has(v, Feature::Assets)) f.assets.clear();
  if (!has(v, Feature::LabeledMarkers)) f.labeled_markers.clear();
  if (!has(v, Feature::ForcePlates)) f.force_plates.clear();
  if (!has(v, Feature::Devices)) f.devices.clear();
  f.latency = 0.0F;
  f.timestamp = 0.0;
  f.camera_mid_exposure = f.camera_data_received = f.transmit = 0;
  f.precision_seconds = f.precision_fraction = 0;
  f.params = 0;
}

template <class Io, class F>
void frame(Io& io, F& f, NatNetVersion v) {
  if constexpr (Io::kReading) reset_absent(f, v);
  io.value(f.frame_number);
  frame_blocks(io, f, v);
  frame_tail(io, f, v);
}

}  // namespace legik::natnet::detail
