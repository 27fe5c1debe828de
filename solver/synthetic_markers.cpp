// The marker sets of the synthetic trial: labels and anatomical offsets in the segment frames.
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "solver/synthetic_trial.hpp"

namespace legik {
namespace {

//! A marker of one leg (or a bilateral pelvis marker), described once for both sides.
//! x forward, lat lateral (+ away from the midline), z up, metres at height 1.75 m.
//! right_dz shifts the right side's marker up or down: cluster markers are set at different
//! heights on the two sides so that tracking can tell left from right.
struct SideMarker {
  std::string_view name;
  Segment segment;
  double x;
  double lat;
  double z;
  double right_dz = 0.0;
};

//! Left then right copies of `m`, labelled by `label(side)`.
template <typename LabelFn>
void add_both(std::vector<MarkerDef>& out, const SideMarker& m, Side side, LabelFn label) {
  const double sign = side == Side::Left ? 1.0 : -1.0;
  const double dz = side == Side::Right ? m.right_dz : 0.0;
  out.push_back({label(side, m.name), m.segment, side, Vec3(m.x, sign * m.lat, m.z + dz)});
}

//! a + b + c. (Built by append: g++ 12 at -O3 warns falsely (-Wrestrict) on string operator+.)
std::string concat(std::string_view a, std::string_view b, std::string_view c = {}) {
  std::string s;
  s.reserve(a.size() + b.size() + c.size());
  s.append(a).append(b).append(c);
  return s;
}

std::string_view side_letter(Side side) { return side == Side::Left ? "L" : "R"; }

std::string prefixed(Side side, std::string_view name) { return concat(side_letter(side), name); }

//! Pelvis markers interleaved L/R, then every leg marker of the left side, then of the right.
template <std::size_t P, std::size_t L, typename PelvisLabel>
std::vector<MarkerDef> assemble(const std::array<SideMarker, P>& pelvis,
                                const std::array<SideMarker, L>& leg, PelvisLabel pelvis_label) {
  std::vector<MarkerDef> out;
  for (const auto& m : pelvis) {
    add_both(out, m, Side::Left, pelvis_label);
    add_both(out, m, Side::Right, pelvis_label);
  }
  for (const Side side : {Side::Left, Side::Right}) {
    for (const auto& m : leg) add_both(out, m, side, prefixed);
  }
  return out;
}

std::vector<MarkerDef> plugin_gait() {
  static constexpr std::array<SideMarker, 2> kPelvis{{
      {"ASI", Segment::Pelvis, 0.050, 0.120, 0.075},
      {"PSI", Segment::Pelvis, -0.110, 0.045, 0.090},
  }};
  static constexpr std::array<SideMarker, 6> kLeg{{
      {"THI", Segment::Thigh, 0.010, 0.080, -0.250, 0.040},
      {"KNE", Segment::Thigh, 0.000, 0.050, -0.42875},
      {"TIB", Segment::Shank, 0.010, 0.055, -0.230, 0.040},
      {"ANK", Segment::Shank, 0.000, 0.035, -0.4305},
      {"HEE", Segment::Foot, -0.075, 0.000, -0.035},
      {"TOE", Segment::Foot, 0.140, 0.000, -0.035},
  }};
  auto out = assemble(kPelvis, kLeg, prefixed);
  // SACR sits on the midline between the PSIS markers, after them (Plug-in Gait order).
  out.insert(out.begin() + 4, MarkerDef{"SACR", Segment::Pelvis, Side::Centre, Vec3(-0.120, 0.0, 0.085)});
  return out;
}

std::vector<MarkerDef> optitrack_baseline() {
  static constexpr std::array<SideMarker, 2> kPelvis{{
      {"Front", Segment::Pelvis, 0.050, 0.125, 0.080},
      {"Back", Segment::Pelvis, -0.105, 0.070, 0.100},
  }};
  static constexpr std::array<SideMarker, 8> kLeg{{
      {"Thigh", Segment::Thigh, 0.020, 0.085, -0.200, 0.040},
      {"KneeOut", Segment::Thigh, 0.000, 0.050, -0.42875},
      {"Shin", Segment::Shank, 0.050, 0.020, -0.170, 0.040},
      {"AnkleOut", Segment::Shank, 0.000, 0.035, -0.4305},
      {"Heel", Segment::Foot, -0.075, 0.000, -0.030},
      {"ToeOut", Segment::Foot, 0.120, 0.045, -0.045},
      {"ToeIn", Segment::Foot, 0.130, -0.035, -0.045},
      {"ToeTip", Segment::Foot, 0.200, 0.005, -0.050},
  }};
  // Motive spells the waist markers WaistLFront / WaistRBack: the side sits inside the name.
  const auto waist = [](Side side, std::string_view name) {
    return concat("Waist", side_letter(side), name);
  };
  return assemble(kPelvis, kLeg, waist);
}

std::vector<MarkerDef> rizzoli() {
  static constexpr std::array<SideMarker, 2> kPelvis{{
      {"ASIS", Segment::Pelvis, 0.050, 0.120, 0.075},
      {"PSIS", Segment::Pelvis, -0.110, 0.045, 0.090},
  }};
  // Thesis Appendix B order; ME, MM and SM are the calibration-only medial markers.
  static constexpr std::array<SideMarker, 14> kLeg{{
      {"GT", Segment::Thigh, -0.010, 0.085, -0.010},
      {"TH", Segment::Thigh, 0.050, 0.060, -0.220, 0.050},
      {"LE", Segment::Thigh, 0.000, 0.050, -0.42875},
      {"HF", Segment::Shank, -0.015, 0.045, -0.050},
      {"TT", Segment::Shank, 0.045, 0.000, -0.060},
      {"SK", Segment::Shank, 0.040, 0.030, -0.200, 0.050},
      {"LM", Segment::Shank, -0.005, 0.035, -0.440},
      {"CA", Segment::Foot, -0.075, 0.000, -0.030},
      {"VM", Segment::Foot, 0.120, 0.045, -0.045},
      {"FM", Segment::Foot, 0.130, -0.030, -0.040},
      {"DP1", Segment::Foot, 0.190, -0.025, -0.050},
      {"ME", Segment::Thigh, 0.000, -0.050, -0.42875},
      {"MM", Segment::Shank, 0.005, -0.035, -0.4305},
      {"SM", Segment::Foot, 0.135, 0.000, -0.035},
  }};
  return assemble(kPelvis, kLeg, prefixed);
}

//! CAST-style segment clusters (cast.json): four markers on the lateral thigh and shank, no knee
//! or ankle marker; the foot by heel and the 1st and 5th metatarsal heads.
std::vector<MarkerDef> cast_clusters() {
  static constexpr std::array<SideMarker, 1> kPelvis{{
      {"_ASIS", Segment::Pelvis, 0.050, 0.120, 0.075},
  }};
  static constexpr std::array<SideMarker, 11> kLeg{{
      {"_THIGH_1", Segment::Thigh, 0.030, 0.085, -0.150, 0.030},
      {"_THIGH_2", Segment::Thigh, -0.030, 0.085, -0.160, 0.030},
      {"_THIGH_3", Segment::Thigh, 0.030, 0.075, -0.260, 0.030},
      {"_THIGH_4", Segment::Thigh, -0.030, 0.075, -0.270, 0.030},
      {"_SHANK_1", Segment::Shank, 0.030, 0.060, -0.120, 0.030},
      {"_SHANK_2", Segment::Shank, -0.030, 0.060, -0.130, 0.030},
      {"_SHANK_3", Segment::Shank, 0.030, 0.050, -0.230, 0.030},
      {"_SHANK_4", Segment::Shank, -0.030, 0.050, -0.240, 0.030},
      {"_HEEL", Segment::Foot, -0.075, 0.000, -0.035},
      {"_MT_1", Segment::Foot, 0.140, -0.035, -0.040},
      {"_MT_5", Segment::Foot, 0.120, 0.040, -0.040},
  }};
  auto out = assemble(kPelvis, kLeg, prefixed);
  out.insert(out.begin() + 2, MarkerDef{"SACRUM", Segment::Pelvis, Side::Centre, Vec3(-0.120, 0.0, 0.085)});
  return out;
}

}  // namespace

std::vector<MarkerDef> marker_definitions(MarkerSet set) {
  switch (set) {
    case MarkerSet::PluginGait:
      return plugin_gait();
    case MarkerSet::OptitrackBaseline:
      return optitrack_baseline();
    case MarkerSet::Rizzoli:
      return rizzoli();
    case MarkerSet::CastClusters:
      return cast_clusters();
  }
  return {};
}

const std::vector<std::string>& joint_centre_labels() {
  static const std::vector<std::string> kLabels{"LHJC", "LKJC", "LAJC", "LTJC",
                                                "RHJC", "RKJC", "RAJC", "RTJC"};
  return kLabels;
}

std::string_view to_string(MarkerSet set) noexcept {
  switch (set) {
    case MarkerSet::PluginGait:
      return "plugin-gait";
    case MarkerSet::OptitrackBaseline:
      return "optitrack-baseline";
    case MarkerSet::Rizzoli:
      return "rizzoli";
    case MarkerSet::CastClusters:
      return "cast";
  }
  return "?";
}

std::optional<MarkerSet> parse_marker_set(std::string_view name) noexcept {
  for (const auto set : {MarkerSet::PluginGait, MarkerSet::OptitrackBaseline, MarkerSet::Rizzoli,
                         MarkerSet::CastClusters}) {
    if (name == to_string(set)) return set;
  }
  return std::nullopt;
}

}  // namespace legik
