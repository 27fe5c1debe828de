#include "protocol/natnet_trial.hpp"

#include "protocol/subjects.hpp"

namespace legik::natnet {
namespace {

LabeledMarker labeled(std::size_t set, std::size_t marker, const Vec3f& pos) noexcept {
  LabeledMarker lm;
  lm.id = (static_cast<std::uint32_t>(set + 1) << 16) | static_cast<std::uint32_t>(marker + 1);
  lm.pos = pos;
  lm.size = 0.014F;
  lm.params = 0x08;  // has model
  return lm;
}

}  // namespace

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
    if (markers[i].valid()) frame.labeled_markers.push_back(labeled(kTrialModelId - 1, i, set.markers[i]));
  }
  frame.other_markers.clear();
  frame.rigid_bodies.clear();
  frame.assets.clear();
  frame.force_plates.clear();
  frame.devices.clear();
}

std::vector<SubjectMarkerSet> subject_marker_sets(const Trial& trial) {
  std::vector<SubjectMarkerSet> sets;
  for (const Subject& subject : find_subjects(trial)) {
    if (subject.name.empty()) continue;
    SubjectMarkerSet set{subject.name, {}, subject.points};
    for (const std::size_t p : subject.points) set.markers.push_back(trial.labels[p].substr(subject.prefix.size()));
    sets.push_back(std::move(set));
  }
  return sets;
}

ModelDef subject_model_def(std::span<const SubjectMarkerSet> sets, std::span<const SetState> states) {
  ModelDef model;
  MarkerSetDesc all{kAllMarkerSet, {}};
  for (std::size_t s = 0; s < sets.size(); ++s) {
    if (states[s] == SetState::Absent) continue;
    model.descriptions.emplace_back(MarkerSetDesc{sets[s].name, sets[s].markers});
    for (const std::string& m : sets[s].markers) all.markers.push_back(sets[s].name + "_" + m);
  }
  model.descriptions.emplace_back(std::move(all));
  return model;
}

void subject_frame(const Trial& trial, std::size_t k, std::span<const SubjectMarkerSet> sets,
                   std::span<const SetState> states, AxisConversion axes, Frame& frame) {
  const auto markers = trial.frame(k);
  std::size_t present = 0;
  for (const SetState state : states) present += state == SetState::Absent ? 0 : 1;
  frame.marker_sets.resize(present + 1);
  MarkerSetData& all = frame.marker_sets[present];
  all.name.assign(kAllMarkerSet);
  all.markers.clear();
  frame.labeled_markers.clear();
  std::size_t out = 0;
  for (std::size_t s = 0; s < sets.size(); ++s) {
    if (states[s] == SetState::Absent) continue;
    MarkerSetData& set = frame.marker_sets[out++];
    set.name.assign(sets[s].name);
    set.markers.resize(sets[s].points.size());
    for (std::size_t i = 0; i < sets[s].points.size(); ++i) {
      const Marker& m = markers[sets[s].points[i]];
      // Motive streams a set member it does not see at the origin and leaves it out of the
      // labeled list; a marker the file lacks stays NaN, as in trial_frame.
      set.markers[i] = states[s] == SetState::Occluded ? Vec3f{} : convert_axes(m, axes);
      all.markers.push_back(set.markers[i]);
      if (states[s] == SetState::Visible && m.valid()) frame.labeled_markers.push_back(labeled(s, i, set.markers[i]));
    }
  }
  frame.skeletons.clear();
  frame.other_markers.clear();
  frame.rigid_bodies.clear();
  frame.assets.clear();
  frame.force_plates.clear();
  frame.devices.clear();
}

}  // namespace legik::natnet
