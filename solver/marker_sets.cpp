#include "solver/marker_sets.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <stdexcept>

namespace legik {
namespace {

//! Replaces every "{s}" in `pattern` with the side letter ("L" / "R").
std::string for_side(std::string_view pattern, Side side) {
  const std::string_view letter = side == Side::Left ? "L" : "R";
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern.substr(i, 3) == "{s}") {
      out += letter;
      i += 2;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

std::vector<std::string> for_side(const std::vector<std::string_view>& patterns, Side side) {
  std::vector<std::string> out;
  for (std::string_view p : patterns) out.push_back(for_side(p, side));
  return out;
}

struct PresetPattern {
  std::string_view name;
  std::vector<std::string_view> pelvis;
  std::vector<std::string_view> chain;
  std::vector<std::string_view> roles;
  std::vector<std::string_view> foot;
  std::string_view knee;
};

MarkerSet make_preset(const PresetPattern& p) {
  MarkerSet set;
  set.name = std::string(p.name);
  for (std::string_view l : p.pelvis) set.pelvis.emplace_back(l);
  for (Side side : kSides) {
    LegMarkerNames& leg = set.legs[index(side)];
    leg.chain = for_side(p.chain, side);
    leg.roles.assign(p.roles.begin(), p.roles.end());
    leg.foot = for_side(p.foot, side);
    leg.knee = for_side(p.knee, side);
  }
  return set;
}

std::vector<MarkerSet> build_presets() {
  const std::vector<std::string_view> four{"origin", "knee", "heel", "toe"};
  const std::vector<std::string_view> five{"root", "origin", "knee", "heel", "toe"};
  const std::vector<PresetPattern> patterns{
      {"plug-in-gait", {"LASI", "RASI", "LPSI", "RPSI", "SACR"},
       {"{s}ASI", "{s}KNE", "{s}HEE", "{s}TOE"}, four, {"{s}HEE", "{s}TOE", "{s}ANK"}, "{s}KNE"},
      {"optitrack", {"WaistLFront", "WaistRFront", "WaistLBack", "WaistRBack"},
       {"Waist{s}Front", "{s}KneeOut", "{s}Heel", "{s}ToeTip"}, four,
       {"{s}Heel", "{s}ToeTip", "{s}AnkleOut"}, "{s}KneeOut"},
      {"rizzoli", {"LASIS", "RASIS", "LPSIS", "RPSIS"}, {"{s}GT", "{s}LE", "{s}CA", "{s}FM"}, four,
       {"{s}CA", "{s}FM", "{s}LM"}, "{s}LE"},
      {"rizzoli-asis", {"LASIS", "RASIS", "LPSIS", "RPSIS"},
       {"{s}ASIS", "{s}GT", "{s}LE", "{s}CA", "{s}FM"}, five, {"{s}CA", "{s}FM", "{s}LM"}, "{s}LE"},
      {"rizzoli-psis", {"LASIS", "RASIS", "LPSIS", "RPSIS"},
       {"{s}PSIS", "{s}GT", "{s}LE", "{s}CA", "{s}FM"}, five, {"{s}CA", "{s}FM", "{s}LM"}, "{s}LE"},
      // Codamotion / OpenSim-tutorial dotted names (L.ASIS, L.Knee, ...).
      {"codamotion", {"L.ASIS", "R.ASIS", "L.PSIS", "R.PSIS"},
       {"{s}.ASIS", "{s}.Knee", "{s}.Heel", "{s}.Toe"}, four, {"{s}.Heel", "{s}.Toe", "{s}.Ankle"},
       "{s}.Knee"},
      // OpenSim gait models (walking2.c3d): lateral femoral condyle, calcaneus, 2nd metatarsal.
      {"opensim", {"LASI", "RASI", "LPSI", "RPSI"}, {"{s}ASI", "{s}LFC", "{s}CAL", "{s}MT2"}, four,
       {"{s}CAL", "{s}MT2", "{s}LMAL"}, "{s}LFC"},
  };
  std::vector<MarkerSet> out;
  for (const PresetPattern& p : patterns) out.push_back(make_preset(p));
  return out;
}

std::vector<std::string> split_spec(std::string_view spec) {
  std::vector<std::string> out;
  std::string token;
  auto flush = [&] {
    const auto b = token.find_first_not_of(" \t");
    const auto e = token.find_last_not_of(" \t");
    out.push_back(b == std::string::npos ? std::string() : token.substr(b, e - b + 1));
    token.clear();
  };
  for (char c : spec) {
    if (c == ';' || c == ',') {
      flush();
    } else {
      token += c;
    }
  }
  flush();
  return out;
}

std::vector<std::string> roles_for(std::size_t n) {
  std::vector<std::string> roles(n, "joint");
  roles.front() = "origin";
  roles.back() = "toe";
  if (n >= 4) {
    roles[n - 3] = "knee";
    roles[n - 2] = "heel";
  }
  if (n == 5) roles[0] = "root", roles[1] = "origin";
  return roles;
}

bool is_index(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string missing_needed(const MarkerSet& set, std::span<const std::string> labels,
                           MarkerNeeds needs) {
  for (const LegMarkerNames& leg : set.legs) {
    for (const std::string& l : leg.chain) {
      if (needs == MarkerNeeds::Chain && find_label(labels, l) == kNoMarker) return l;
    }
    if (needs == MarkerNeeds::Tracked) {
      if (leg.foot.empty()) return "(no foot cluster)";
      for (const std::string& l : leg.foot) {
        if (find_label(labels, l) == kNoMarker) return l;
      }
      if (find_label(labels, leg.knee) == kNoMarker) return leg.knee;
    }
  }
  if (needs == MarkerNeeds::Tracked) {
    const auto found = std::count_if(set.pelvis.begin(), set.pelvis.end(), [&](const auto& l) {
      return find_label(labels, l) != kNoMarker;
    });
    if (found < 3) return "(fewer than 3 pelvis markers)";
  }
  return {};
}

}  // namespace

const std::vector<MarkerSet>& marker_set_presets() {
  static const std::vector<MarkerSet> presets = build_presets();
  return presets;
}

const MarkerSet& marker_set_preset(std::string_view name) {
  std::string names;
  for (const MarkerSet& s : marker_set_presets()) {
    if (s.name == name) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw std::invalid_argument("unknown marker set '" + std::string(name) + "' (known: " + names +
                              ")");
}

MarkerSet explicit_marker_set(std::string_view left_spec, std::string_view right_spec) {
  MarkerSet set;
  set.name = "explicit";
  const std::array<std::string_view, 2> specs{left_spec, right_spec};
  for (Side side : kSides) {
    std::vector<std::string> chain = split_spec(specs[index(side)]);
    const std::string who = "explicit " + std::string(to_string(side)) + " chain '" +
                            std::string(specs[index(side)]) + "': ";
    if (chain.size() < 3 || chain.size() > 8) {
      throw std::invalid_argument(who + "needs 3..8 labels or indices, has " +
                                  std::to_string(chain.size()));
    }
    for (const std::string& t : chain) {
      if (t.empty()) throw std::invalid_argument(who + "has an empty entry");
    }
    LegMarkerNames& leg = set.legs[index(side)];
    leg.roles = roles_for(chain.size());
    leg.chain = std::move(chain);
  }
  return set;
}

std::string normalize_label(std::string_view label) {
  const auto colon = label.rfind(':');
  if (colon != std::string_view::npos) label.remove_prefix(colon + 1);
  std::string out;
  for (char c : label) {
    if (c == '.' || c == '_' || c == '-' || c == ' ') continue;
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

std::size_t find_label(std::span<const std::string> labels, std::string_view label) {
  if (is_index(label)) {
    std::size_t i = 0;
    const auto [ptr, ec] = std::from_chars(label.data(), label.data() + label.size(), i);
    return (ec == std::errc() && i < labels.size()) ? i : kNoMarker;
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] == label) return i;
  }
  const std::string key = normalize_label(label);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (normalize_label(labels[i]) == key) return i;
  }
  return kNoMarker;
}

DetectedMarkerSet detect_marker_set(std::span<const std::string> labels, MarkerNeeds needs) {
  std::string tried;
  for (const MarkerSet& set : marker_set_presets()) {
    const std::string missing = missing_needed(set, labels, needs);
    if (missing.empty()) {
      std::string reason = "marker set '" + set.name + "' detected: chain " +
                           set.legs[0].chain.front();
      for (std::size_t i = 1; i < set.legs[0].chain.size(); ++i) {
        reason += "->" + set.legs[0].chain[i];
      }
      return {set, reason + " (and right side) found in the labels"};
    }
    tried += (tried.empty() ? "" : "; ") + set.name + ": no " + missing;
  }
  throw std::invalid_argument("no marker-set preset matches the labels (" + tried +
                              "); give explicit chains");
}

ResolvedMarkerSet resolve_marker_set(const MarkerSet& set, std::span<const std::string> labels,
                                     MarkerNeeds needs) {
  const std::string missing = missing_needed(set, labels, needs);
  if (!missing.empty()) {
    throw std::invalid_argument("marker set '" + set.name + "': label or index '" + missing +
                                "' not found among the " + std::to_string(labels.size()) +
                                " points");
  }
  ResolvedMarkerSet out;
  for (const std::string& l : set.pelvis) {
    const std::size_t i = find_label(labels, l);
    if (i != kNoMarker) out.pelvis.push_back(i);
  }
  for (Side side : kSides) {
    const LegMarkerNames& names = set.legs[index(side)];
    ResolvedLeg& leg = out.legs[index(side)];
    for (const std::string& l : names.chain) leg.chain.push_back(find_label(labels, l));
    for (const std::string& l : names.foot) leg.foot.push_back(find_label(labels, l));
    if (!names.knee.empty()) leg.knee = find_label(labels, names.knee);
  }
  return out;
}

}  // namespace legik
