#include "config/resolve_chain.hpp"

#include <algorithm>

#include "config/config_error.hpp"

namespace legik {
namespace {

std::size_t resolve_joint(const JointRef& joint, const std::vector<std::string>& labels,
                          const std::string& where, std::string_view source) {
  if (joint.index) {
    if (*joint.index >= labels.size()) {
      throw ConfigError(where, "point index " + std::to_string(*joint.index) + " is out of range: " +
                                   std::string(source) + " has " + std::to_string(labels.size()) +
                                   " points (0.." + std::to_string(labels.size() == 0 ? 0 : labels.size() - 1) +
                                   "; `legik inspect` lists them)");
    }
    return *joint.index;
  }
  const auto it = std::find(labels.begin(), labels.end(), joint.label);
  if (it == labels.end()) {
    throw ConfigError(where, "unknown joint \"" + joint.label + "\": no point with this label in " +
                                 std::string(source) + " (`legik inspect` lists them)");
  }
  return static_cast<std::size_t>(it - labels.begin());
}

std::string chain_text(const ResolvedChain& chain) {
  std::string out = "{";
  for (std::size_t i = 0; i < chain.labels.size(); ++i) out += (i ? ";" : "") + chain.labels[i];
  return out + "}";
}

}  // namespace

ResolvedChain resolve_chain(std::string name, const ChainSpec& spec, const std::vector<std::string>& labels,
                            const ChainOrigin& origin, std::string_view source) {
  if (spec.joints.size() < 2) {
    throw ConfigError(origin.joints, "the " + name + " chain needs at least 2 joints (root and tip), got " +
                                         std::to_string(spec.joints.size()));
  }
  ResolvedChain out;
  out.name = std::move(name);
  for (const auto& joint : spec.joints) {
    const std::size_t p = resolve_joint(joint, labels, origin.joints, source);
    if (std::find(out.points.begin(), out.points.end(), p) != out.points.end()) {
      throw ConfigError(origin.joints, "joint " + joint.text() + " (point " + std::to_string(p) + " " +
                                           labels[p] + ") appears twice in the chain");
    }
    out.points.push_back(p);
    out.labels.push_back(labels[p]);
  }
  out.limits.resize(out.points.size());
  for (const auto& c : spec.constraints) {
    const std::size_t p = resolve_joint(c.joint, labels, origin.constraints, source);
    const auto it = std::find(out.points.begin(), out.points.end(), p);
    if (it == out.points.end()) {
      throw ConfigError(origin.constraints, "constraint for joint " + c.joint.text() + " (" + labels[p] +
                                                "), which is not in the " + out.name + " chain " + chain_text(out));
    }
    out.limits[static_cast<std::size_t>(it - out.points.begin())] = c;
  }
  return out;
}

}  // namespace legik
