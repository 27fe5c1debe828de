#include "config/chain_config.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "config/config_error.hpp"
#include "config/leg_setup.hpp"
#include "solver/marker_sets.hpp"

namespace legik {
namespace {

using nlohmann::json;

std::string join(const std::vector<std::string_view>& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

//! RFC 6901: '~' -> "~0", '/' -> "~1".
std::string pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return "/" + out;
}

std::string describe(const json& v) {
  if (v.is_string()) return "\"" + v.get<std::string>() + "\"";
  if (v.is_object() || v.is_array()) return std::string("an ") + v.type_name();
  return v.dump();
}

const json& expect_object(const json& v, const std::string& path) {
  if (!v.is_object()) throw ConfigError(path, "expected an object, got " + describe(v));
  return v;
}

void reject_unknown_keys(const json& obj, const std::string& path,
                         const std::vector<std::string_view>& allowed) {
  for (const auto& [key, value] : obj.items()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      throw ConfigError(path + pointer_token(key), "unknown key (expected one of: " + join(allowed) + ")");
    }
  }
}

std::string read_name(const json& v, const std::string& path, const std::vector<std::string_view>& allowed) {
  if (!v.is_string()) throw ConfigError(path, "expected a string, got " + describe(v));
  const auto s = v.get<std::string>();
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    throw ConfigError(path, "unknown value \"" + s + "\" (expected one of: " + join(allowed) + ")");
  }
  return s;
}

double read_number(const json& v, const std::string& path, double lo, double hi, bool lo_open) {
  if (!v.is_number()) throw ConfigError(path, "expected a number, got " + describe(v));
  const double d = v.get<double>();
  const bool below = lo_open ? d <= lo : d < lo;
  if (!std::isfinite(d) || below || d > hi) {
    throw ConfigError(path, "value " + v.dump() + " is out of range " + (lo_open ? "(" : "[") +
                                json(lo).dump() + ", " + json(hi).dump() + "]");
  }
  return d;
}

std::int64_t read_integer(const json& v, const std::string& path, std::int64_t lo, std::int64_t hi) {
  if (!v.is_number_integer()) throw ConfigError(path, "expected an integer, got " + describe(v));
  const bool too_big = v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi);
  if (too_big || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi) {
    throw ConfigError(path, "value " + v.dump() + " is out of range [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  }
  return v.get<std::int64_t>();
}

JointRef read_joint(const json& v, const std::string& path) {
  if (v.is_number_unsigned()) return JointRef{v.get<std::size_t>(), {}};
  if (v.is_string() && !v.get<std::string>().empty()) return parse_joint_ref(v.get<std::string>());
  throw ConfigError(path, "expected a point label (non-empty string) or a 0-based point index "
                          "(non-negative integer), got " + describe(v));
}

JointConstraint read_constraint(const std::string& key, const json& v, const std::string& path) {
  expect_object(v, path);
  reject_unknown_keys(v, path, {"up", "down", "left", "right"});
  JointConstraint c;
  c.joint = parse_joint_ref(key);
  double* fields[] = {&c.up_deg, &c.down_deg, &c.left_deg, &c.right_deg};
  const char* names[] = {"up", "down", "left", "right"};
  for (int i = 0; i < 4; ++i) {
    if (!v.contains(names[i])) throw ConfigError(path, std::string("missing key \"") + names[i] + "\" (degrees)");
    *fields[i] = read_number(v.at(names[i]), path + "/" + names[i], 0.0, 180.0, false);
  }
  return c;
}

ChainSpec read_chain(const json& v, const std::string& path) {
  expect_object(v, path);
  reject_unknown_keys(v, path, {"joints", "constraints"});
  if (!v.contains("joints")) throw ConfigError(path, "missing key \"joints\"");
  const json& joints = v.at("joints");
  if (!joints.is_array()) throw ConfigError(path + "/joints", "expected an array, got " + describe(joints));
  ChainSpec chain;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    chain.joints.push_back(read_joint(joints[i], path + "/joints/" + std::to_string(i)));
  }
  if (v.contains("constraints")) {
    const std::string cpath = path + "/constraints";
    for (const auto& [key, value] : expect_object(v.at("constraints"), cpath).items()) {
      if (key.empty()) throw ConfigError(cpath + pointer_token(key), "empty joint name");
      chain.constraints.push_back(read_constraint(key, value, cpath + pointer_token(key)));
    }
  }
  return chain;
}

CalibrationSpec read_calibration(const json& v, const std::string& path) {
  expect_object(v, path);
  reject_unknown_keys(v, path, {"frames", "seconds", "trial"});
  if (v.size() != 1) throw ConfigError(path, "expected exactly one of: frames, seconds, trial");
  CalibrationSpec c;
  if (v.contains("frames")) {
    c.kind = CalibrationKind::Frames;
    c.frames = static_cast<std::size_t>(read_integer(v.at("frames"), path + "/frames", 1, 100'000'000));
  } else if (v.contains("seconds")) {
    c.kind = CalibrationKind::Seconds;
    c.seconds = read_number(v.at("seconds"), path + "/seconds", 0.0, 1e6, true);
  } else {
    const json& t = v.at("trial");
    if (!t.is_string() || t.get<std::string>().empty()) {
      throw ConfigError(path + "/trial", "expected a file path (non-empty string), got " + describe(t));
    }
    c.kind = CalibrationKind::Trial;
    c.trial = t.get<std::string>();
  }
  return c;
}

SolverSettings read_solver(const json& v, const std::string& path) {
  expect_object(v, path);
  reject_unknown_keys(v, path, {"tolerance", "max_iterations"});
  SolverSettings s;
  if (v.contains("tolerance")) s.tolerance_m = read_number(v.at("tolerance"), path + "/tolerance", 0.0, 0.1, true);
  if (v.contains("max_iterations")) {
    s.max_iterations = static_cast<int>(read_integer(v.at("max_iterations"), path + "/max_iterations", 1, 10'000));
  }
  return s;
}

json chain_to_json(const ChainSpec& chain) {
  json joints = json::array();
  for (const auto& j : chain.joints) {
    if (j.index) {
      joints.push_back(*j.index);
    } else {
      joints.push_back(j.label);
    }
  }
  json out = {{"joints", joints}};
  if (!chain.constraints.empty()) {
    json cs = json::object();
    for (const auto& c : chain.constraints) {
      cs[c.joint.text()] = {{"up", c.up_deg}, {"down", c.down_deg}, {"left", c.left_deg}, {"right", c.right_deg}};
    }
    out["constraints"] = cs;
  }
  return out;
}

void validate_chain(const ChainSpec& chain, const std::string& path) {
  if (chain.joints.size() < 2) {
    throw ConfigError(path + "/joints", "a chain needs at least 2 joints (root and tip), got " +
                                            std::to_string(chain.joints.size()));
  }
  for (std::size_t i = 0; i < chain.joints.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (chain.joints[i] == chain.joints[k]) {
        throw ConfigError(path + "/joints/" + std::to_string(i),
                          "joint " + chain.joints[i].text() + " appears twice in the chain");
      }
    }
  }
  for (std::size_t i = 0; i < chain.constraints.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (chain.constraints[i].joint == chain.constraints[k].joint) {
        const JointRef& j = chain.constraints[i].joint;
        throw ConfigError(path + "/constraints" + pointer_token(j.text()),
                          "joint " + j.text() + " is constrained twice" +
                              (j.index ? " (two keys name point index " + j.text() + ")" : ""));
      }
    }
  }
  for (const auto& c : chain.constraints) {
    for (double a : {c.up_deg, c.down_deg, c.left_deg, c.right_deg}) {
      if (!std::isfinite(a) || a < 0.0 || a > 180.0) {
        throw ConfigError(path + "/constraints" + pointer_token(c.joint.text()),
                          "angles must be within [0, 180] degrees");
      }
    }
  }
}

}  // namespace

std::string JointRef::text() const { return index ? std::to_string(*index) : label; }

const std::vector<std::string_view>& markerset_names() {
  // "auto" then one name per preset (each protocol file of config/marker_sets, compiled in, then
  // the protocols' heel-less chains), in detection order.
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out{"auto"};
    for (const LegMarkerSet& s : marker_set_presets()) out.push_back(schema_markerset_name(s.name));
    return out;
  }();
  static const std::vector<std::string_view> k(names.begin(), names.end());
  return k;
}

bool is_protocol_file(std::string_view markerset) {
  return markerset.size() > 5 && markerset.substr(markerset.size() - 5) == ".json";
}
const std::vector<std::string_view>& model_names() {
  static const std::vector<std::string_view> k{"auto", "thesis", "tracked", "cluster"};
  return k;
}
const std::vector<std::string_view>& variant_names() {
  static const std::vector<std::string_view> k{"auto", "unconstrained", "sacrum", "constrained", "prior"};
  return k;
}
const std::vector<std::string_view>& algorithm_names() {
  static const std::vector<std::string_view> k{"fabrik", "ccd", "analytic", "lsq"};
  return k;
}

JointRef parse_joint_ref(std::string_view text) {
  if (text.empty()) throw std::invalid_argument("empty joint name");
  const bool digits = std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (digits && text.size() <= 9) return JointRef{std::stoul(std::string(text)), {}};
  return JointRef{std::nullopt, std::string(text)};
}

ChainConfig chain_config_from_json(const json& j) {
  expect_object(j, "");
  reject_unknown_keys(j, "", {"markerset", "model", "variant", "algorithm", "chains", "calibration", "solver"});
  ChainConfig c;
  if (j.contains("markerset")) {
    const json& m = j.at("markerset");
    c.markerset = m.is_string() && is_protocol_file(m.get<std::string>()) ? m.get<std::string>()
                                                                          : read_name(m, "/markerset", markerset_names());
  }
  if (j.contains("model")) c.model = read_name(j.at("model"), "/model", model_names());
  if (j.contains("variant")) c.variant = read_name(j.at("variant"), "/variant", variant_names());
  if (j.contains("algorithm")) c.algorithm = read_name(j.at("algorithm"), "/algorithm", algorithm_names());
  if (j.contains("chains")) {
    const json& chains = expect_object(j.at("chains"), "/chains");
    reject_unknown_keys(chains, "/chains", {"left", "right"});
    if (chains.contains("left")) c.left = read_chain(chains.at("left"), "/chains/left");
    if (chains.contains("right")) c.right = read_chain(chains.at("right"), "/chains/right");
  }
  if (j.contains("calibration")) c.calibration = read_calibration(j.at("calibration"), "/calibration");
  if (j.contains("solver")) c.solver = read_solver(j.at("solver"), "/solver");
  validate(c);
  return c;
}

json to_json(const ChainConfig& c) {
  json out = {{"markerset", c.markerset}, {"model", c.model}, {"variant", c.variant}, {"algorithm", c.algorithm}};
  json chains = json::object();
  if (c.left) chains["left"] = chain_to_json(*c.left);
  if (c.right) chains["right"] = chain_to_json(*c.right);
  if (!chains.empty()) out["chains"] = chains;
  switch (c.calibration.kind) {
    case CalibrationKind::Default: break;
    case CalibrationKind::Frames: out["calibration"] = {{"frames", c.calibration.frames}}; break;
    case CalibrationKind::Seconds: out["calibration"] = {{"seconds", c.calibration.seconds}}; break;
    case CalibrationKind::Trial: out["calibration"] = {{"trial", c.calibration.trial}}; break;
  }
  out["solver"] = {{"tolerance", c.solver.tolerance_m}, {"max_iterations", c.solver.max_iterations}};
  return out;
}

void validate(const ChainConfig& config) {
  if (config.left) validate_chain(*config.left, "/chains/left");
  if (config.right) validate_chain(*config.right, "/chains/right");
}

}  // namespace legik
