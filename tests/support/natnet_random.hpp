#pragma once

// Seeded random NatNet messages for property tests. Only the fields the version carries are
// set, so a parse of the encoding must give the same value back.

#include <random>
#include <string>

#include "protocol/natnet_types.hpp"
#include "protocol/natnet_version.hpp"

namespace legik::test {

namespace nn = legik::natnet;

class NatNetRandom {
 public:
  NatNetRandom(std::mt19937& rng, nn::NatNetVersion v) : rng_(rng), v_(v) {}

  int count(int max) { return std::uniform_int_distribution<int>(0, max)(rng_); }
  float real() { return std::uniform_real_distribution<float>(-3.0F, 3.0F)(rng_); }
  std::int32_t i32() { return std::uniform_int_distribution<std::int32_t>(-100000, 100000)(rng_); }
  std::int16_t i16() { return static_cast<std::int16_t>(count(0x7FFF)); }
  std::uint64_t u64() { return std::uniform_int_distribution<std::uint64_t>()(rng_); }
  nn::Vec3f vec3() { return {real(), real(), real()}; }
  nn::Quatf quat() { return {real(), real(), real(), real()}; }
  std::string name() {
    std::string s(static_cast<std::size_t>(count(12)), 'a');
    for (auto& c : s) c = static_cast<char>('A' + count(25));
    return s;
  }
  template <class T, class Fn>
  std::vector<T> list(int max, Fn&& make) {
    std::vector<T> out(static_cast<std::size_t>(count(max)));
    for (auto& e : out) e = make();
    return out;
  }
  bool has(nn::Feature f) const { return nn::has(v_, f); }

  nn::RigidBodyData rigid_body() {
    nn::RigidBodyData rb;
    rb.id = i32();
    rb.pos = vec3();
    rb.quat = quat();
    if (has(nn::Feature::RbMarkerList)) rb.markers = list<nn::Vec3f>(4, [&] { return vec3(); });
    if (has(nn::Feature::RbMarkerIdsSizes)) {
      for (std::size_t i = 0; i < rb.markers.size(); ++i) {
        rb.marker_ids.push_back(i32());
        rb.marker_sizes.push_back(real());
      }
    }
    if (has(nn::Feature::RbMeanError)) rb.mean_error = real();
    if (has(nn::Feature::RbParams)) rb.params = i16();
    return rb;
  }
  nn::LabeledMarker labeled() {
    nn::LabeledMarker m;
    m.id = std::uniform_int_distribution<std::uint32_t>()(rng_);
    m.pos = vec3();
    m.size = real();
    if (has(nn::Feature::LabeledMarkerParams)) m.params = i16();
    if (has(nn::Feature::LabeledMarkerResidual)) m.residual = real();
    return m;
  }
  nn::AnalogData analog() {
    nn::AnalogData a;
    a.id = i32();
    a.channels = list<nn::AnalogChannel>(3, [&] {
      return nn::AnalogChannel{list<float>(4, [&] { return real(); })};
    });
    return a;
  }

  nn::Frame frame();
  nn::RigidBodyDesc rigid_body_desc();
  nn::DataDescription description();

 private:
  std::mt19937& rng_;
  nn::NatNetVersion v_;
};

inline nn::Frame NatNetRandom::frame() {
  nn::Frame f;
  f.frame_number = i32();
  f.marker_sets = list<nn::MarkerSetData>(3, [&] {
    return nn::MarkerSetData{name(), list<nn::Vec3f>(5, [&] { return vec3(); })};
  });
  f.other_markers = list<nn::Vec3f>(4, [&] { return vec3(); });
  f.rigid_bodies = list<nn::RigidBodyData>(3, [&] { return rigid_body(); });
  if (has(nn::Feature::Skeletons)) {
    f.skeletons = list<nn::SkeletonData>(2, [&] {
      return nn::SkeletonData{i32(), list<nn::RigidBodyData>(3, [&] { return rigid_body(); })};
    });
  }
  if (has(nn::Feature::Assets)) {
    f.assets = list<nn::AssetData>(2, [&] {
      return nn::AssetData{i32(), list<nn::RigidBodyData>(2, [&] { return rigid_body(); }),
                           list<nn::LabeledMarker>(3, [&] { return labeled(); })};
    });
  }
  if (has(nn::Feature::LabeledMarkers)) {
    f.labeled_markers = list<nn::LabeledMarker>(8, [&] { return labeled(); });
  }
  if (has(nn::Feature::ForcePlates)) f.force_plates = list<nn::AnalogData>(2, [&] { return analog(); });
  if (has(nn::Feature::Devices)) f.devices = list<nn::AnalogData>(2, [&] { return analog(); });
  if (has(nn::Feature::Latency)) f.latency = real();
  f.timecode = static_cast<std::uint32_t>(u64());
  f.timecode_subframe = static_cast<std::uint32_t>(u64());
  if (has(nn::Feature::TimestampF32)) f.timestamp = static_cast<double>(real());
  if (has(nn::Feature::TimestampF64)) f.timestamp = std::uniform_real_distribution<double>(0, 1e5)(rng_);
  if (has(nn::Feature::HiResStamps)) {
    f.camera_mid_exposure = u64();
    f.camera_data_received = u64();
    f.transmit = u64();
  }
  if (has(nn::Feature::PrecisionStamps)) {
    f.precision_seconds = static_cast<std::uint32_t>(u64());
    f.precision_fraction = static_cast<std::uint32_t>(u64());
  }
  if (has(nn::Feature::FrameParams)) f.params = i16();
  return f;
}

inline nn::RigidBodyDesc NatNetRandom::rigid_body_desc() {
  nn::RigidBodyDesc d;
  d.name = name();
  d.id = i32();
  d.parent_id = i32();
  d.offset = vec3();
  if (has(nn::Feature::RbDescRotation)) d.rotation = quat();
  if (has(nn::Feature::RbDescMarkers)) {
    d.marker_offsets = list<nn::Vec3f>(4, [&] { return vec3(); });
    for (std::size_t i = 0; i < d.marker_offsets.size(); ++i) {
      d.active_labels.push_back(i32());
      if (has(nn::Feature::RbDescMarkerNames)) d.marker_names.push_back(name());
    }
  }
  return d;
}

inline nn::DataDescription NatNetRandom::description() {
  switch (count(6)) {
    case 0: return nn::MarkerSetDesc{name(), list<std::string>(5, [&] { return name(); })};
    case 1: return rigid_body_desc();
    case 2:
      return nn::SkeletonDesc{name(), i32(),
                              list<nn::RigidBodyDesc>(3, [&] { return rigid_body_desc(); })};
    case 3: {
      nn::ForcePlateDesc p{i32(), name(), real(), real(), vec3(), {}, {}, i32(), i32(), {}};
      for (auto& c : p.calibration) c = real();
      for (auto& c : p.corners) c = vec3();
      p.channels = list<std::string>(6, [&] { return name(); });
      return p;
    }
    case 4:
      return nn::DeviceDesc{i32(), name(), name(), i32(), i32(),
                            list<std::string>(4, [&] { return name(); })};
    case 5: return nn::CameraDesc{name(), vec3(), quat()};
    default: {
      nn::AssetDesc a{name(), i32(), i32(), {}, {}};
      a.rigid_bodies = list<nn::RigidBodyDesc>(2, [&] { return rigid_body_desc(); });
      a.markers = list<nn::AssetMarkerDesc>(3, [&] {
        return nn::AssetMarkerDesc{name(), i32(), vec3(), real(), i16()};
      });
      return a;
    }
  }
}

inline nn::Frame random_frame(std::mt19937& rng, nn::NatNetVersion v) {
  return NatNetRandom(rng, v).frame();
}

inline nn::ModelDef random_model_def(std::mt19937& rng, nn::NatNetVersion v) {
  NatNetRandom r(rng, v);
  nn::ModelDef m;
  m.descriptions = r.list<nn::DataDescription>(6, [&] { return r.description(); });
  return m;
}

inline nn::Sender random_sender(NatNetRandom& r) {
  nn::Sender s;
  s.name = r.name();
  for (auto& b : s.app_version) b = static_cast<std::uint8_t>(r.count(255));
  for (auto& b : s.natnet_version) b = static_cast<std::uint8_t>(r.count(255));
  return s;
}

//! Any message other than FRAMEOFDATA / MODELDEF.
inline nn::Message random_command_message(std::mt19937& rng) {
  NatNetRandom r(rng, {3, 0});
  auto bytes = [&](int max) {
    return r.list<std::byte>(max, [&] { return static_cast<std::byte>(r.count(255)); });
  };
  switch (r.count(13)) {
    case 0: {
      nn::Connect c;
      if (r.count(1) == 1) c.sender = random_sender(r);
      if (c.sender && r.count(1) == 1) {
        c.options = nn::ConnectionOptions{static_cast<std::uint8_t>(r.count(1)), {4, 2, 0, 0}};
        c.trailing = bytes(4);
      }
      return c;
    }
    case 1: {
      nn::ServerInfo s;
      s.sender = random_sender(r);
      s.has_connection_info = r.count(1) == 1;
      if (s.has_connection_info) {
        s.high_res_clock_frequency = r.u64();
        s.data_port = static_cast<std::uint16_t>(r.count(65535));
        s.is_multicast = r.count(1) == 1;
        s.multicast_address = {239, 255, 42, static_cast<std::uint8_t>(r.count(255))};
      }
      return s;
    }
    case 2: return nn::Request{r.name() + ",1"};
    case 3: return nn::Response{bytes(9)};
    case 4: return nn::RequestModelDef{};
    case 5: return nn::RequestFrameOfData{};
    case 6: return nn::MessageString{r.name()};
    case 7: return nn::Disconnect{};
    case 8: return nn::KeepAlive{};
    case 9: return nn::DisconnectByTimeout{};
    case 10: return nn::EchoRequest{r.u64()};
    case 11: return nn::EchoResponse{r.u64(), r.u64()};
    case 12: return nn::Discovery{random_sender(r)};
    default: return nn::UnrecognizedRequest{bytes(264)};
  }
}

}  // namespace legik::test
