#include "tools/natnet_json.hpp"

#include <cstdlib>
#include <string>
#include <type_traits>

#include <fmt/format.h>

namespace legik::cli {
namespace {

using nlohmann::json;
namespace nn = natnet;

//! A float as the double with its shortest decimal form (0.1272162, not 0.12721621990203857).
double num(float f) { return std::strtod(fmt::format("{}", f).c_str(), nullptr); }
json vec(const nn::Vec3f& v) { return json::array({num(v.x), num(v.y), num(v.z)}); }
json quat(const nn::Quatf& q) { return json::array({num(q.x), num(q.y), num(q.z), num(q.w)}); }
json floats(const std::vector<float>& values) {
  json out = json::array();
  for (float f : values) out.push_back(num(f));
  return out;
}

template <class V>
json vec_list(const V& list) {
  json out = json::array();
  for (const auto& p : list) out.push_back(vec(p));
  return out;
}

std::string version_text(const std::array<std::uint8_t, 4>& v) {
  return std::to_string(v[0]) + "." + std::to_string(v[1]) + "." + std::to_string(v[2]) + "." +
         std::to_string(v[3]);
}

json rigid_body(const nn::RigidBodyData& rb) {
  json j{{"id", rb.id},
         {"pos", vec(rb.pos)},
         {"quat", quat(rb.quat)},
         {"mean_error", num(rb.mean_error)},
         {"tracking_valid", rb.tracking_valid()},
         {"params", rb.params}};
  if (!rb.markers.empty()) {
    j["markers"] = vec_list(rb.markers);
    j["marker_ids"] = rb.marker_ids;
    j["marker_sizes"] = floats(rb.marker_sizes);
  }
  return j;
}

json labeled(const nn::LabeledMarker& m) {
  return {{"id", m.id},         {"model_id", m.model_id()}, {"marker_id", m.marker_id()},
          {"pos", vec(m.pos)},  {"size", num(m.size)},      {"params", m.params},
          {"residual", num(m.residual)}};
}

json analog(const nn::AnalogData& a) {
  json channels = json::array();
  for (const auto& c : a.channels) channels.push_back(floats(c.samples));
  return {{"id", a.id}, {"channels", channels}};
}

template <class V, class Fn>
json list(const V& items, Fn&& fn) {
  json out = json::array();
  for (const auto& item : items) out.push_back(fn(item));
  return out;
}

json rigid_body_desc(const nn::RigidBodyDesc& d) {
  return {{"name", d.name},
          {"id", d.id},
          {"parent_id", d.parent_id},
          {"offset", vec(d.offset)},
          {"rotation", quat(d.rotation)},
          {"marker_offsets", vec_list(d.marker_offsets)},
          {"active_labels", d.active_labels},
          {"marker_names", d.marker_names}};
}

json description(const nn::DataDescription& d) {
  return std::visit(
      [](const auto& desc) -> json {
        using T = std::decay_t<decltype(desc)>;
        if constexpr (std::is_same_v<T, nn::MarkerSetDesc>) {
          return {{"type", "marker_set"}, {"name", desc.name}, {"markers", desc.markers}};
        } else if constexpr (std::is_same_v<T, nn::RigidBodyDesc>) {
          json j = rigid_body_desc(desc);
          j["type"] = "rigid_body";
          return j;
        } else if constexpr (std::is_same_v<T, nn::SkeletonDesc>) {
          return {{"type", "skeleton"}, {"name", desc.name}, {"id", desc.id},
                  {"bones", list(desc.bones, rigid_body_desc)}};
        } else if constexpr (std::is_same_v<T, nn::ForcePlateDesc>) {
          return {{"type", "force_plate"}, {"id", desc.id}, {"serial", desc.serial},
                  {"width", num(desc.width)}, {"length", num(desc.length)}, {"origin", vec(desc.origin)},
                  {"plate_type", desc.plate_type}, {"channels", desc.channels}};
        } else if constexpr (std::is_same_v<T, nn::DeviceDesc>) {
          return {{"type", "device"}, {"id", desc.id}, {"name", desc.name},
                  {"serial", desc.serial}, {"device_type", desc.device_type},
                  {"channels", desc.channels}};
        } else if constexpr (std::is_same_v<T, nn::CameraDesc>) {
          return {{"type", "camera"}, {"name", desc.name}, {"position", vec(desc.position)},
                  {"orientation", quat(desc.orientation)}};
        } else {
          return {{"type", "asset"}, {"name", desc.name}, {"id", desc.id},
                  {"asset_type", desc.asset_type},
                  {"rigid_bodies", list(desc.rigid_bodies, rigid_body_desc)},
                  {"markers", list(desc.markers, [](const nn::AssetMarkerDesc& m) {
                     return json{{"name", m.name}, {"id", m.id}, {"pos", vec(m.pos)},
                                 {"size", num(m.size)}, {"params", m.params}};
                   })}};
        }
      },
      d);
}

json sender(const nn::Sender& s) {
  return {{"app_name", s.name},
          {"app_version", version_text(s.app_version)},
          {"natnet_version", version_text(s.natnet_version)}};
}

json bytes_hex(const std::vector<std::byte>& bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (auto b : bytes) {
    out.push_back(kHex[std::to_integer<unsigned>(b) >> 4]);
    out.push_back(kHex[std::to_integer<unsigned>(b) & 0xF]);
  }
  return out;
}

}  // namespace

json to_json(const nn::Frame& f) {
  return {{"message", "frame_of_data"},
          {"frame_number", f.frame_number},
          {"marker_sets", list(f.marker_sets,
                               [](const nn::MarkerSetData& s) {
                                 return json{{"name", s.name}, {"markers", vec_list(s.markers)}};
                               })},
          {"other_markers", vec_list(f.other_markers)},
          {"rigid_bodies", list(f.rigid_bodies, rigid_body)},
          {"skeletons", list(f.skeletons,
                             [](const nn::SkeletonData& s) {
                               return json{{"id", s.id}, {"bones", list(s.bones, rigid_body)}};
                             })},
          {"assets", list(f.assets,
                          [](const nn::AssetData& a) {
                            return json{{"id", a.id},
                                        {"rigid_bodies", list(a.rigid_bodies, rigid_body)},
                                        {"markers", list(a.markers, labeled)}};
                          })},
          {"labeled_markers", list(f.labeled_markers, labeled)},
          {"force_plates", list(f.force_plates, analog)},
          {"devices", list(f.devices, analog)},
          {"latency", num(f.latency)},
          {"timecode", f.timecode},
          {"timecode_subframe", f.timecode_subframe},
          {"timestamp", f.timestamp},
          {"camera_mid_exposure", f.camera_mid_exposure},
          {"camera_data_received", f.camera_data_received},
          {"transmit", f.transmit},
          {"precision_timestamp_secs", f.precision_seconds},
          {"precision_timestamp_fractional_secs", f.precision_fraction},
          {"params", f.params}};
}

json to_json(const nn::ModelDef& model) {
  return {{"message", "model_def"},
          {"descriptions", list(model.descriptions, description)},
          {"skipped_unknown", model.skipped_unknown}};
}

json to_json(const nn::ServerInfo& info) {
  json j = sender(info.sender);
  j["message"] = "server_info";
  if (info.has_connection_info) {
    j["high_res_clock_frequency"] = info.high_res_clock_frequency;
    j["data_port"] = info.data_port;
    j["is_multicast"] = info.is_multicast;
    const auto& a = info.multicast_address;
    j["multicast_address"] = std::to_string(a[0]) + "." + std::to_string(a[1]) + "." +
                             std::to_string(a[2]) + "." + std::to_string(a[3]);
  }
  return j;
}

json to_json(const nn::Message& message) {
  json j = std::visit(
      [](const auto& m) -> json {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, nn::Frame> || std::is_same_v<T, nn::ModelDef> ||
                      std::is_same_v<T, nn::ServerInfo>) {
          return to_json(m);
        } else if constexpr (std::is_same_v<T, nn::Connect>) {
          json c = m.sender ? sender(*m.sender) : json::object();
          if (m.options) {
            c["subscribed_data_only"] = m.options->subscribed_data_only;
            c["bitstream_version"] = version_text(m.options->bitstream_version);
          }
          return c;
        } else if constexpr (std::is_same_v<T, nn::Discovery>) {
          return sender(m.sender);
        } else if constexpr (std::is_same_v<T, nn::Request>) {
          return {{"command", m.command}};
        } else if constexpr (std::is_same_v<T, nn::MessageString>) {
          return {{"text", m.text}};
        } else if constexpr (std::is_same_v<T, nn::Response> ||
                             std::is_same_v<T, nn::UnrecognizedRequest>) {
          return {{"payload_hex", bytes_hex(m.payload)}};
        } else if constexpr (std::is_same_v<T, nn::EchoRequest>) {
          return {{"client_timestamp", m.client_timestamp}};
        } else if constexpr (std::is_same_v<T, nn::EchoResponse>) {
          return {{"request_timestamp", m.request_timestamp},
                  {"server_receive_ticks", m.server_receive_ticks}};
        } else {
          return json::object();
        }
      },
      message);
  j["message"] = nn::message_name(static_cast<std::uint16_t>(nn::message_id(message)));
  return j;
}

namespace {
void text_into(const json& v, int indent, std::string& out) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  for (auto it = v.begin(); it != v.end(); ++it) {
    const std::string key = v.is_object() ? it.key() : "-";
    const bool nested = (it->is_object() && !it->empty()) ||
                        (it->is_array() && !it->empty() && !(*it)[0].is_number());
    if (nested) {
      out += pad + key + ":\n";
      text_into(*it, indent + 2, out);
    } else {
      out += pad + key + ": " + it->dump() + "\n";
    }
  }
}
}  // namespace

std::string to_text(const json& value) {
  std::string out;
  text_into(value, 0, out);
  return out;
}

}  // namespace legik::cli
