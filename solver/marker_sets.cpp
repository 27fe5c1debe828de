#include "solver/marker_sets.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <atomic>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace legik {

// Generated from config/marker_sets by cmake/embed_text.cmake.
const std::vector<std::pair<std::string_view, std::string_view>>& embedded_marker_set_files();

namespace {

//! Replaces every "{s}" in `pattern` with the side token.
std::string for_side(std::string_view pattern, std::string_view token) {
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern.substr(i, 3) == "{s}") {
      out += token;
      i += 2;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

std::vector<std::string> string_list(const nlohmann::ordered_json& j, const std::string& where) {
  if (!j.is_array()) throw std::invalid_argument(where + " must be an array of strings");
  std::vector<std::string> out;
  for (const auto& e : j) {
    if (!e.is_string() || e.get<std::string>().empty()) throw std::invalid_argument(where + " must hold non-empty strings");
    out.push_back(e.get<std::string>());
  }
  return out;
}

std::atomic<std::size_t> g_match_runs{0};

}  // namespace

MarkerProtocol parse_marker_protocol(std::string_view json_text, std::string_view source) {
  const std::string who = "marker protocol " + std::string(source) + ": ";
  nlohmann::ordered_json j;  // keeps the landmarks in file order
  try {
    j = nlohmann::ordered_json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(who + "not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw std::invalid_argument(who + "must be a JSON object");
  static const std::vector<std::string> keys{"name", "priority", "description", "side", "pelvis",
                                             "landmarks", "chain", "foot", "knee",
                                             "thigh_cluster", "shank_cluster", "foot_cluster"};
  for (const auto& [k, v] : j.items()) {
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) throw std::invalid_argument(who + "unknown key '" + k + "'");
  }
  MarkerProtocol p;
  p.source = std::string(source);
  try {
    p.name = j.at("name").get<std::string>();
    p.priority = j.value("priority", 1000);
    p.description = j.value("description", std::string());
    const auto& side = j.at("side");
    p.side = {side.at("left").get<std::string>(), side.at("right").get<std::string>()};
    if (j.contains("pelvis")) p.pelvis = string_list(j["pelvis"], who + "pelvis");
    for (const auto& [name, alts] : j.at("landmarks").items()) {
      p.landmarks.emplace_back(name, string_list(alts, who + "landmarks/" + name));
    }
    if (j.contains("chain")) p.chain = string_list(j["chain"], who + "chain");
    if (j.contains("foot")) p.foot = string_list(j["foot"], who + "foot");
    p.knee = j.value("knee", std::string());
    if (j.contains("thigh_cluster")) p.thigh_cluster = string_list(j["thigh_cluster"], who + "thigh_cluster");
    if (j.contains("shank_cluster")) p.shank_cluster = string_list(j["shank_cluster"], who + "shank_cluster");
    if (j.contains("foot_cluster")) p.foot_cluster = string_list(j["foot_cluster"], who + "foot_cluster");
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(who + e.what());
  }
  if (p.name.empty()) throw std::invalid_argument(who + "empty name");
  const bool clusters = !p.thigh_cluster.empty() || !p.shank_cluster.empty() || !p.foot_cluster.empty();
  if (clusters && (p.thigh_cluster.size() < 3 || p.shank_cluster.size() < 3 || p.foot_cluster.size() < 3)) {
    throw std::invalid_argument(who + "thigh_cluster, shank_cluster and foot_cluster need 3 or more labels each");
  }
  if (p.chain.empty() && !clusters) throw std::invalid_argument(who + "needs a chain or segment clusters");
  if (!p.chain.empty() && p.chain.size() != 4 && p.chain.size() != 5) {
    throw std::invalid_argument(who + "chain needs 4 landmarks (origin, knee, heel, toe) or 5 (with a root)");
  }
  auto known = [&](const std::string& l) {
    return std::any_of(p.landmarks.begin(), p.landmarks.end(), [&](const auto& e) { return e.first == l; });
  };
  std::vector<std::string> used = p.chain;
  used.insert(used.end(), p.foot.begin(), p.foot.end());
  if (!p.knee.empty()) used.push_back(p.knee);
  for (const std::string& l : used) {
    if (!known(l)) throw std::invalid_argument(who + "'" + l + "' is not one of its landmarks");
  }
  return p;
}

MarkerProtocol load_marker_protocol_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("marker protocol " + path + ": cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_marker_protocol(text.str(), path);
}

const std::vector<MarkerProtocol>& marker_protocols() {
  static const std::vector<MarkerProtocol> protocols = [] {
    std::vector<MarkerProtocol> out;
    for (const auto& [name, text] : embedded_marker_set_files()) out.push_back(parse_marker_protocol(text, name));
    std::stable_sort(out.begin(), out.end(), [](const MarkerProtocol& a, const MarkerProtocol& b) {
      return a.priority != b.priority ? a.priority < b.priority : a.name < b.name;
    });
    return out;
  }();
  return protocols;
}

std::string landmark_labels(const MarkerProtocol& p, std::string_view landmark, LegSide side) {
  for (const auto& [name, alts] : p.landmarks) {
    if (name != landmark) continue;
    std::string out;
    for (const std::string& a : alts) {
      if (!out.empty()) out += '|';
      out += for_side(a, p.side[leg_index(side)]);
    }
    return out;
  }
  return {};
}

LegMarkerSet to_marker_set(const MarkerProtocol& p) {
  LegMarkerSet set;
  set.name = p.name;
  set.pelvis = p.pelvis;
  for (LegSide side : kLegSides) {
    LegMarkerNames& leg = set.legs[leg_index(side)];
    for (const std::string& l : p.chain) leg.chain.push_back(landmark_labels(p, l, side));
    if (!p.chain.empty()) {
      leg.roles = p.chain.size() == 5 ? std::vector<std::string>{"root", "origin", "knee", "heel", "toe"}
                                      : std::vector<std::string>{"origin", "knee", "heel", "toe"};
    }
    for (const std::string& l : p.foot) leg.foot.push_back(landmark_labels(p, l, side));
    if (!p.knee.empty()) leg.knee = landmark_labels(p, p.knee, side);
    const std::string& token = p.side[leg_index(side)];
    for (const std::string& l : p.thigh_cluster) leg.thigh.push_back(for_side(l, token));
    for (const std::string& l : p.shank_cluster) leg.shank.push_back(for_side(l, token));
    for (const std::string& l : p.foot_cluster) leg.foot_cluster.push_back(for_side(l, token));
  }
  return set;
}

std::optional<LegMarkerSet> to_no_heel_set(const MarkerProtocol& p) {
  auto has = [&](std::string_view l) {
    return std::any_of(p.landmarks.begin(), p.landmarks.end(), [&](const auto& e) { return e.first == l; });
  };
  if (p.chain.size() != 4 || p.chain.front() != "asis") return std::nullopt;
  const std::string ankle = has("ankle_lateral") ? "ankle_lateral" : has("ankle_joint") ? "ankle_joint" : "";
  if (ankle.empty()) return std::nullopt;
  LegMarkerSet set;
  set.name = p.name + "-no-heel";
  set.pelvis = p.pelvis;
  set.hip_regression = true;
  for (LegSide side : kLegSides) {
    LegMarkerNames& leg = set.legs[leg_index(side)];
    for (const std::string& l : {p.chain[0], p.chain[1], ankle, p.chain[3]}) {
      leg.chain.push_back(landmark_labels(p, l, side));
    }
    leg.roles = {"hip", "knee", "ankle", "toe"};
  }
  return set;
}

namespace {

std::vector<LegMarkerSet> build_presets() {
  std::vector<LegMarkerSet> out;
  for (const MarkerProtocol& p : marker_protocols()) out.push_back(to_marker_set(p));
  for (const MarkerProtocol& p : marker_protocols()) {
    if (auto set = to_no_heel_set(p)) out.push_back(std::move(*set));
  }
  return out;
}

//! "A|B" -> the first synonym present in `labels` (the pattern, not the recording's spelling);
//! unchanged when none is.
std::string bound_label(const std::string& alts, std::span<const std::string> labels) {
  if (alts.find('|') == std::string::npos) return alts;
  std::size_t b = 0;
  for (;;) {
    const std::size_t e = alts.find('|', b);
    const std::string one = alts.substr(b, e == std::string::npos ? std::string::npos : e - b);
    if (find_label(labels, one) != kNoMarker) return one;
    if (e == std::string::npos) return alts;
    b = e + 1;
  }
}

LegMarkerSet bind_marker_set(LegMarkerSet set, std::span<const std::string> labels) {
  for (std::string& l : set.pelvis) l = bound_label(l, labels);
  for (LegMarkerNames& leg : set.legs) {
    for (std::string& l : leg.chain) l = bound_label(l, labels);
    for (std::string& l : leg.foot) l = bound_label(l, labels);
    if (!leg.knee.empty()) leg.knee = bound_label(leg.knee, labels);
    for (auto* cluster : {&leg.thigh, &leg.shank, &leg.foot_cluster}) {
      for (std::string& l : *cluster) l = bound_label(l, labels);
    }
  }
  return set;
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

std::size_t count_found(const std::vector<std::string>& cluster, std::span<const std::string> labels) {
  return static_cast<std::size_t>(std::count_if(cluster.begin(), cluster.end(), [&](const auto& l) {
    return find_label(labels, l) != kNoMarker;
  }));
}

std::string missing_needed(const LegMarkerSet& set, std::span<const std::string> labels,
                           MarkerNeeds needs) {
  if (needs == MarkerNeeds::Chain && set.legs[0].chain.empty()) return "(no thesis chain: a segment-cluster set)";
  if (needs == MarkerNeeds::Cluster) {
    if (count_found(set.pelvis, labels) < 3) return "(fewer than 3 pelvis markers)";
    for (LegSide side : kLegSides) {
      const LegMarkerNames& leg = set.legs[leg_index(side)];
      const std::string who = std::string(to_string(side)) + " ";
      if (leg.foot_cluster.empty()) return "(no segment clusters)";
      if (count_found(leg.thigh, labels) < 3) return "(" + who + "thigh cluster: fewer than 3 markers)";
      if (count_found(leg.shank, labels) < 3) return "(" + who + "shank cluster: fewer than 3 markers)";
      if (find_label(labels, leg.foot_cluster[0]) == kNoMarker) return leg.foot_cluster[0];
      if (count_found(leg.foot_cluster, labels) < 3) return "(" + who + "foot cluster: fewer than 3 markers)";
    }
    return {};
  }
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

const std::vector<LegMarkerSet>& marker_set_presets() {
  static const std::vector<LegMarkerSet> presets = build_presets();
  return presets;
}

const LegMarkerSet& marker_set_preset(std::string_view name) {
  if (name.size() > 5 && name.substr(name.size() - 5) == ".json") {
    // A user protocol file: loaded once per path (setup only, never on the frame path).
    static std::mutex mutex;
    static std::map<std::string, LegMarkerSet, std::less<>> files;
    const std::lock_guard lock(mutex);
    auto it = files.find(name);
    if (it == files.end()) {
      it = files.emplace(std::string(name), to_marker_set(load_marker_protocol_file(std::string(name)))).first;
    }
    return it->second;
  }
  std::string names;
  for (const LegMarkerSet& s : marker_set_presets()) {
    if (s.name == name) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw std::invalid_argument("unknown marker set '" + std::string(name) + "' (known: " + names +
                              ", or a protocol file NAME.json)");
}

LegMarkerSet explicit_marker_set(std::string_view left_spec, std::string_view right_spec) {
  LegMarkerSet set;
  set.name = "explicit";
  const std::array<std::string_view, 2> specs{left_spec, right_spec};
  for (LegSide side : kLegSides) {
    std::vector<std::string> chain = split_spec(specs[leg_index(side)]);
    const std::string who = "explicit " + std::string(to_string(side)) + " chain '" +
                            std::string(specs[leg_index(side)]) + "': ";
    if (chain.size() < 3 || chain.size() > 8) {
      throw std::invalid_argument(who + "needs 3..8 labels or indices, has " +
                                  std::to_string(chain.size()));
    }
    for (const std::string& t : chain) {
      if (t.empty()) throw std::invalid_argument(who + "has an empty entry");
    }
    LegMarkerNames& leg = set.legs[leg_index(side)];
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
  if (const auto bar = label.find('|'); bar != std::string_view::npos) {
    const std::size_t first = find_label(labels, label.substr(0, bar));
    return first != kNoMarker ? first : find_label(labels, label.substr(bar + 1));
  }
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

ProtocolMatch match_protocol(const MarkerProtocol& p, std::span<const std::string> labels) {
  ProtocolMatch m;
  m.protocol = &p;
  // The heel-less chain's landmarks (to_no_heel_set): the chain with the ankle for the heel.
  const bool has_no_heel = to_no_heel_set(p).has_value();
  std::vector<std::string> no_heel;
  if (has_no_heel) {
    const bool lateral = std::any_of(p.landmarks.begin(), p.landmarks.end(),
                                     [](const auto& e) { return e.first == "ankle_lateral"; });
    no_heel = {p.chain[0], p.chain[1], lateral ? "ankle_lateral" : "ankle_joint", p.chain[3]};
  } else {
    m.missing_no_heel.push_back("no heel-less chain (the protocol's chain does not start at the ASIS or it names no ankle)");
  }
  if (p.chain.empty()) m.missing_chain.push_back("no thesis chain (a segment-cluster protocol)");
  if (p.foot_cluster.empty()) m.missing_cluster.push_back("no segment clusters in the protocol");
  for (LegSide side : kLegSides) {
    const std::string token = p.side[leg_index(side)];
    const std::array<std::pair<const char*, const std::vector<std::string>*>, 3> clusters{
        {{"thigh", &p.thigh_cluster}, {"shank", &p.shank_cluster}, {"foot", &p.foot_cluster}}};
    for (const auto& [segment, patterns] : clusters) {
      if (patterns->empty()) continue;
      std::vector<std::string> names;
      for (const std::string& l : *patterns) names.push_back(for_side(l, token));
      const std::size_t n = count_found(names, labels);
      if (n < 3) {
        m.missing_cluster.push_back(std::string(to_string(side)) + " " + segment + " cluster (" +
                                    std::to_string(n) + " of " + names.front() + "...; 3 needed)");
      }
      if (std::string_view(segment) == "foot" && find_label(labels, names.front()) == kNoMarker) {
        m.missing_cluster.push_back(std::string(to_string(side)) + " toe (" + names.front() + ")");
      }
    }
    auto& out = m.landmarks[leg_index(side)];
    for (const auto& entry : p.landmarks) {
      const std::size_t i = find_label(labels, landmark_labels(p, entry.first, side));
      out.emplace_back(entry.first, i == kNoMarker ? std::string() : labels[i]);
      if (i != kNoMarker) ++m.landmarks_found;
    }
    auto found = [&](const std::string& landmark) {
      return std::any_of(out.begin(), out.end(), [&](const auto& e) { return e.first == landmark && !e.second.empty(); });
    };
    auto lack = [&](const std::string& landmark) {
      return std::string(to_string(side)) + " " + landmark + " (" + landmark_labels(p, landmark, side) + ")";
    };
    for (const std::string& l : p.chain) {
      if (found(l)) {
        ++m.chain_found;
      } else {
        m.missing_chain.push_back(lack(l));
      }
    }
    if (has_no_heel) {
      for (const std::string& l : no_heel) {
        if (!found(l)) m.missing_no_heel.push_back(lack(l));
      }
    }
    if (p.foot.empty()) m.missing_tracked.push_back(std::string(to_string(side)) + " foot cluster (none in the protocol)");
    std::vector<std::string> tracked = p.foot;
    if (!p.knee.empty()) tracked.push_back(p.knee);
    for (const std::string& l : tracked) {
      if (!found(l)) m.missing_tracked.push_back(lack(l));
    }
  }
  const auto pelvis = std::count_if(p.pelvis.begin(), p.pelvis.end(),
                                    [&](const auto& l) { return find_label(labels, l) != kNoMarker; });
  if (pelvis < 3) {
    m.missing_tracked.push_back("pelvis cluster (" + std::to_string(pelvis) + " of the 3 needed)");
    if (!p.foot_cluster.empty()) m.missing_cluster.push_back("pelvis cluster (" + std::to_string(pelvis) + " of the 3 needed)");
  }
  return m;
}

std::vector<ProtocolMatch> match_protocols(std::span<const std::string> labels) {
  ++g_match_runs;
  std::vector<ProtocolMatch> out;
  for (const MarkerProtocol& p : marker_protocols()) out.push_back(match_protocol(p, labels));
  std::stable_sort(out.begin(), out.end(), [](const ProtocolMatch& a, const ProtocolMatch& b) {
    const bool ca = a.missing_chain.empty(), cb = b.missing_chain.empty();
    if (ca != cb) return ca;
    if (ca) return false;  // complete ones keep the protocol order
    const bool na = a.missing_no_heel.empty(), nb = b.missing_no_heel.empty();
    if (na != nb) return na;
    if (na) return false;
    const bool sa = a.missing_cluster.empty(), sb = b.missing_cluster.empty();
    if (sa != sb) return sa;
    if (sa) return false;
    if (a.chain_found != b.chain_found) return a.chain_found > b.chain_found;
    return a.landmarks_found > b.landmarks_found;
  });
  return out;
}

std::size_t protocol_match_runs() noexcept { return g_match_runs.load(); }

namespace {

//! The label of `landmark` on `side` in the first match that found it ("" when none did).
std::string guess(const std::vector<ProtocolMatch>& matches, const std::string& landmark, LegSide side) {
  for (const ProtocolMatch& m : matches) {
    for (const auto& [name, label] : m.landmarks[leg_index(side)]) {
      if (name == landmark && !label.empty()) return label;
    }
  }
  return {};
}

//! A ready --joints-left=... --joints-right=... line: the closest protocol's chain, each gap filled
//! from any protocol that found the same landmark (an ankle stands in for a missing heel), "?"
//! where nothing did.
std::string joints_line(const std::vector<ProtocolMatch>& matches) {
  // The closest protocol that has a thesis chain (segment-cluster protocols have none).
  const auto with_chain = std::find_if(matches.begin(), matches.end(),
                                       [](const ProtocolMatch& m) { return !m.protocol->chain.empty(); });
  const MarkerProtocol& best = *(with_chain != matches.end() ? with_chain : matches.begin())->protocol;
  std::string line;
  for (LegSide side : kLegSides) {
    std::string chain;
    for (const std::string& l : best.chain) {
      std::string label = guess(matches, l, side);
      for (const char* stand_in : {"ankle_lateral", "ankle_joint"}) {
        if (label.empty() && l == "heel") label = guess(matches, stand_in, side);
      }
      if (label.empty() && (l == "greater_trochanter" || l == "hip_joint")) label = guess(matches, "asis", side);
      chain += (chain.empty() ? "" : ";") + (label.empty() ? std::string("?") : label);
    }
    line += std::string(line.empty() ? "" : " ") + "--joints-" + std::string(to_string(side)) + "='{" + chain + "}'";
  }
  return line;
}

}  // namespace

std::string unsupported_labels_note(std::span<const std::string> labels) {
  auto count = [&](std::initializer_list<std::string_view> words) {
    return std::count_if(labels.begin(), labels.end(), [&](const std::string& l) {
      const std::string n = normalize_label(l);
      return std::any_of(words.begin(), words.end(), [&](std::string_view w) { return n.find(w) != std::string::npos; });
    });
  };
  const auto thigh = count({"thigh"});
  const auto shank = count({"shank", "shin"});
  const auto knee = count({"knee", "kne", "epicondyl", "fle", "lfc"});
  if (thigh >= 4 && shank >= 4) {
    std::string fits;
    for (const LegMarkerSet& preset : marker_set_presets()) {
      if (fits.empty() && missing_needed(preset, labels, MarkerNeeds::Cluster).empty()) fits = preset.name;
    }
    return std::to_string(thigh) + " thigh and " + std::to_string(shank) + " shank cluster markers but " +
           (knee == 0 ? "no knee marker" : "no complete chain") + ": " +
           (fits.empty() ? "the segment-cluster leg model (--model cluster) needs a protocol naming its clusters "
                           "(thigh_cluster, shank_cluster, foot_cluster: config/marker_sets/README.md); no built-in "
                           "one has all of them here"
                         : "the segment-cluster leg model solves them (--model cluster or auto, protocol '" + fits + "')");
  }
  const auto below = count({"thigh", "thi", "knee", "kne", "shank", "shin", "tib", "ank", "mall", "heel", "hee",
                            "toe", "met", "foot", "cal", "leg"});
  if (below == 0) return "no markers below the pelvis: legik solves legs only";
  return {};
}

DetectedMarkerSet detect_marker_set(std::span<const std::string> labels, MarkerNeeds needs) {
  // First fit in protocol order (the pick the presets made before they were data).
  ++g_match_runs;
  std::string tried;
  for (const LegMarkerSet& preset : marker_set_presets()) {
    const std::string missing = missing_needed(preset, labels, needs);
    if (missing.empty()) {
      LegMarkerSet set = bind_marker_set(preset, labels);
      if (needs == MarkerNeeds::Cluster) {
        return {set, "marker set '" + set.name + "' detected: pelvis, thigh (" + set.legs[0].thigh.front() +
                         "...), shank (" + set.legs[0].shank.front() + "...) and foot (" +
                         set.legs[0].foot_cluster.front() + "...) clusters (and right side) found in the labels"};
      }
      std::string reason = "marker set '" + set.name + "' detected: chain " +
                           (set.hip_regression ? "hip(" + set.legs[0].chain.front() + ")" : set.legs[0].chain.front());
      for (std::size_t i = 1; i < set.legs[0].chain.size(); ++i) reason += "->" + set.legs[0].chain[i];
      reason += " (and right side) found in the labels";
      if (set.hip_regression) {
        reason += "; no heel chain fits, so hip -> knee -> ankle -> toe with the hip centre regressed from the "
                  "ASIS markers (Bell et al. 1990)";
      }
      return {std::move(set), reason};
    }
    tried += (tried.empty() ? "" : "; ") + preset.name + ": no " + missing;
  }
  const std::vector<ProtocolMatch> matches = match_protocols(labels);
  const ProtocolMatch& best = matches.front();
  std::string found;
  for (LegSide side : kLegSides) {
    std::string list;
    for (const ProtocolMatch& m : matches) {
      for (const auto& [name, label] : m.landmarks[leg_index(side)]) {
        if (label.empty() || list.find(" " + name + "=") != std::string::npos) continue;
        list += " " + name + "=" + label;
      }
    }
    found += std::string(found.empty() ? "" : "; ") + std::string(to_string(side)) + ":" + (list.empty() ? " none" : list);
  }
  const std::vector<std::string>& lacks = needs == MarkerNeeds::Chain     ? best.missing_chain
                                          : needs == MarkerNeeds::Cluster ? best.missing_cluster
                                                                          : best.missing_tracked;
  std::string lack;
  for (const std::string& l : lacks) lack += (lack.empty() ? "" : ", ") + l;
  const std::string note = unsupported_labels_note(labels);
  throw std::invalid_argument("no marker-set preset matches the labels" + (note.empty() ? "" : " (" + note + ")") +
                              ". Landmarks found: " + found +
                              ". Closest protocol: '" + best.protocol->name + "' (" + std::to_string(best.chain_found) +
                              " of " + std::to_string(2 * best.protocol->chain.size()) + " chain landmarks), lacks " +
                              lack + ". Try: " + joints_line(matches) + " (per protocol: " + tried +
                              "); give explicit chains");
}

ResolvedMarkerSet resolve_marker_set(const LegMarkerSet& set, std::span<const std::string> labels,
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
  for (LegSide side : kLegSides) {
    const LegMarkerNames& names = set.legs[leg_index(side)];
    ResolvedLeg& leg = out.legs[leg_index(side)];
    for (const std::string& l : names.chain) leg.chain.push_back(find_label(labels, l));
    for (const std::string& l : names.foot) leg.foot.push_back(find_label(labels, l));
    if (!names.knee.empty()) leg.knee = find_label(labels, names.knee);
    const std::array<std::pair<const std::vector<std::string>*, std::vector<std::size_t>*>, 3> clusters{
        {{&names.thigh, &leg.thigh}, {&names.shank, &leg.shank}, {&names.foot_cluster, &leg.foot_cluster}}};
    for (const auto& [from, to] : clusters) {
      for (const std::string& l : *from) {
        const std::size_t i = find_label(labels, l);
        if (i != kNoMarker) to->push_back(i);
      }
    }
  }
  return out;
}

}  // namespace legik
