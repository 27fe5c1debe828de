#include "protocol/natnet_trial.hpp"

namespace legik::natnet {

ModelDef trial_model_def(const Trial& trial, const std::string& set_name) {
  ModelDef model;
  model.descriptions.emplace_back(MarkerSetDesc{set_name, trial.labels});
  return model;
}

Vec3f convert_axes(const Marker& m, AxisConversion axes) noexcept {
  const auto x = static_cast<float>(m.x);
  const auto y = static_cast<float>(m.y);
  const auto z = static_cast<float>(m.z);
  switch (axes) {
    case AxisConversion::ZUpToYUp: return {x, z, -y};
    case AxisConversion::YUpToZUp: return {x, -z, y};
    case AxisConversion::None: break;
  }
  return {x, y, z};
}

void trial_frame(const Trial& trial, std::size_t k, const std::string& set_name,
                 AxisConversion axes, Frame& frame) {
  marker_frame(trial.frame(k), set_name, axes, frame);
  frame.skeletons.clear();
}

void marker_frame(std::span<const Marker> markers, const std::string& set_name, AxisConversion axes,
                  Frame& frame) {
  frame.marker_sets.resize(1);
  auto& set = frame.marker_sets[0];
  set.name.assign(set_name);
  set.markers.resize(markers.size());
  frame.labeled_markers.clear();
  for (std::size_t i = 0; i < markers.size(); ++i) {
    set.markers[i] = convert_axes(markers[i], axes);
    if (!markers[i].valid()) continue;
    LabeledMarker lm;
    lm.id = (static_cast<std::uint32_t>(kTrialModelId) << 16) | static_cast<std::uint32_t>(i + 1);
    lm.pos = set.markers[i];
    lm.size = 0.014F;
    lm.params = 0x08;  // has model
    frame.labeled_markers.push_back(lm);
  }
  frame.other_markers.clear();
  frame.rigid_bodies.clear();
  frame.assets.clear();
  frame.force_plates.clear();
  frame.devices.clear();
}

}  // namespace legik::natnet
