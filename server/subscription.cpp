#include "server/subscription.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace legik::server {
namespace {

using nlohmann::json;

struct BadRequest {
  std::string message;
};

const json& string_array(const json& j, const char* key) {
  const json& v = j.at(key);
  if (!v.is_array()) throw BadRequest{fmt::format("'{}' must be an array of strings", key)};
  for (const json& e : v) {
    if (!e.is_string()) throw BadRequest{fmt::format("'{}' must be an array of strings", key)};
  }
  return v;
}

// A chain name ("left") selects that chain of every subject; "A:left" only subject A's.
std::uint32_t chains_named(const StreamInfo& info, std::string_view name) {
  std::uint32_t mask = 0;
  for (std::size_t c = 0; c < info.chains.size() && c < kMaxChains; ++c) {
    if (info.chains[c].name == name || chain_key(info.chains[c]) == name) mask |= 1u << c;
  }
  return mask;
}

void apply_chains(const json& j, const StreamInfo& info, Subscription& s) {
  std::uint32_t mask = 0;
  for (const json& e : string_array(j, "chains")) {
    const auto name = e.get<std::string>();
    const std::uint32_t m = chains_named(info, name);
    if (m == 0) throw BadRequest{fmt::format("unknown chain '{}' in 'chains'", name)};
    mask |= m;
  }
  s.chain_mask &= mask;
}

// `subjects` keeps the chains of the subjects named (with `chains`, both must select a chain).
void apply_subjects(const json& j, const StreamInfo& info, Subscription& s) {
  std::uint32_t mask = 0;
  for (const json& e : string_array(j, "subjects")) {
    const auto name = e.get<std::string>();
    const auto it = std::find_if(info.subjects.begin(), info.subjects.end(),
                                 [&](const SubjectInfo& sub) { return sub.name == name; });
    if (it == info.subjects.end()) {
      std::string known;
      for (const SubjectInfo& sub : info.subjects) known += (known.empty() ? "" : ", ") + ("'" + sub.name + "'");
      throw BadRequest{fmt::format("unknown subject '{}' in 'subjects' (the stream has {})", name, known)};
    }
    for (const std::size_t c : it->chains) {
      if (c < kMaxChains) mask |= 1u << c;
    }
  }
  s.chain_mask &= mask;
}

// A joint name selects that joint in every chain that has it; "<chain>.<joint>" also matches.
void apply_joints(const json& j, const StreamInfo& info, Subscription& s) {
  s.joint_mask.fill(0);
  for (const json& e : string_array(j, "joints")) {
    const auto name = e.get<std::string>();
    bool found = false;
    for (std::size_t c = 0; c < info.chains.size() && c < kMaxChains; ++c) {
      const auto& joints = info.chains[c].joints;
      for (std::size_t k = 0; k < joints.size(); ++k) {
        if (joints[k] == name || info.chains[c].name + "." + joints[k] == name ||
            chain_key(info.chains[c]) + "." + joints[k] == name) {
          s.joint_mask[c] |= 1u << k;
          found = true;
        }
      }
    }
    if (!found) throw BadRequest{fmt::format("unknown joint '{}' in 'joints'", name)};
  }
}

void apply_fields(const json& j, Subscription& s) {
  s.fields = 0;
  for (const json& e : string_array(j, "fields")) {
    const auto name = e.get<std::string>();
    if (name == "pos") {
      s.fields |= static_cast<std::uint8_t>(JointField::Pos);
    } else if (name == "measured") {
      s.fields |= static_cast<std::uint8_t>(JointField::Measured);
    } else if (name == "err_m") {
      s.fields |= static_cast<std::uint8_t>(JointField::ErrM);
    } else if (name == "quat_xyzw") {
      s.fields |= static_cast<std::uint8_t>(JointField::QuatXyzw);
    } else {
      throw BadRequest{fmt::format(
          "unknown field '{}' in 'fields' (expected pos, measured, err_m, quat_xyzw)", name)};
    }
  }
}

void apply_rate(const json& j, const StreamInfo& info, Subscription& s) {
  const json& v = j.at("rate_hz");
  if (!v.is_number()) throw BadRequest{"'rate_hz' must be a number"};
  const double rate = v.get<double>();
  if (!std::isfinite(rate) || rate <= 0.0) {
    throw BadRequest{fmt::format("'rate_hz' must be > 0, got {}", rate)};
  }
  s.divisor = info.source.rate_hz > 0.0 ? rate_divisor(info.source.rate_hz, rate) : 1;
  s.rate_hz = info.source.rate_hz / s.divisor;
}

Subscription parse_or_throw(std::string_view text, const StreamInfo& info) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) throw BadRequest{"malformed JSON"};
  if (!j.is_object()) throw BadRequest{"a message must be a JSON object"};
  Subscription s = default_subscription(info);
  for (const auto& [key, value] : j.items()) {
    if (key == "op") continue;
    if (key == "chains") {
      apply_chains(j, info, s);
    } else if (key == "subjects") {
      apply_subjects(j, info, s);
    } else if (key == "joints") {
      apply_joints(j, info, s);
    } else if (key == "fields") {
      apply_fields(j, s);
    } else if (key == "rate_hz") {
      apply_rate(j, info, s);
    } else if (key == "stats") {
      if (!value.is_boolean()) throw BadRequest{"'stats' must be true or false"};
      s.stats = value.get<bool>();
    } else {
      throw BadRequest{fmt::format(
          "unknown key '{}' in subscribe (expected chains, subjects, joints, fields, rate_hz, stats)", key)};
    }
  }
  return s;
}

}  // namespace

Subscription default_subscription(const StreamInfo& info) noexcept {
  Subscription s;
  s.rate_hz = info.source.rate_hz;
  return s;
}

std::uint32_t rate_divisor(double source_hz, double rate_hz) noexcept {
  if (!(rate_hz > 0.0) || !(source_hz > 0.0) || rate_hz >= source_hz) return 1;
  const double d = std::ceil(source_hz / rate_hz - 1e-9);
  if (d >= 1e6) return 1000000;
  return static_cast<std::uint32_t>(d);
}

std::optional<Subscription> parse_subscribe(std::string_view json_text, const StreamInfo& info,
                                            std::string& error) {
  try {
    return parse_or_throw(json_text, info);
  } catch (const BadRequest& e) {
    error = e.message;
  } catch (const nlohmann::json::exception& e) {
    error = e.what();
  }
  return std::nullopt;
}

}  // namespace legik::server
