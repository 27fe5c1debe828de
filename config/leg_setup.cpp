#include "config/leg_setup.hpp"

#include <stdexcept>

#include "config/config_error.hpp"
#include "solver/marker_sets.hpp"

namespace legik {
namespace {

MarkerNeeds needs_of(const ChainConfig& c) {
  return c.model == "tracked" ? MarkerNeeds::Tracked : c.model == "cluster" ? MarkerNeeds::Cluster : MarkerNeeds::Chain;
}

//! A chain entry the leg models' explicit-set parser reads back as the same point: the label,
//! unless it contains a separator or is not the first point with that label (then the index).
std::string spec_entry(const Trial& trial, std::size_t point) {
  const std::string& label = trial.labels[point];
  const bool safe = label.find_first_of(";,") == std::string::npos && trial.find(label) == point &&
                    !label.empty() && label.find_first_not_of("0123456789") != std::string::npos;
  return safe ? label : std::to_string(point);
}

std::string spec_of(const Trial& trial, const ResolvedChain& chain) {
  std::string out;
  for (std::size_t p : chain.points) {
    if (!out.empty()) out += ';';
    out += spec_entry(trial, p);
  }
  return out;
}

//! One JointLimit per chain joint: the given four angles, inactive where none was given.
std::vector<JointLimit> limits_of(const ResolvedChain& chain) {
  std::vector<JointLimit> out(chain.points.size());
  for (std::size_t j = 0; j < chain.limits.size(); ++j) {
    if (!chain.limits[j]) continue;
    const JointConstraint& c = *chain.limits[j];
    out[j] = JointLimit{true, c.up_deg, c.down_deg, c.left_deg, c.right_deg};
  }
  return out;
}

bool has_constraints(const ChainConfig& c) {
  return (c.left && !c.left->constraints.empty()) || (c.right && !c.right->constraints.empty());
}

//! The point labels of each leg's chain for a preset or explicit set resolved on `trial`.
std::array<std::vector<std::string>, 2> chain_labels_of(const LegMarkerSet& set, const Trial& trial) {
  std::array<std::vector<std::string>, 2> out;
  for (std::size_t leg = 0; leg < 2; ++leg) {
    for (const std::string& l : set.legs[leg].chain) {
      const std::size_t p = find_label(trial.labels, l);
      out[leg].push_back(p == kNoMarker ? l : trial.labels[p]);
    }
  }
  return out;
}

//! Binds constraints given for a preset's chain (no explicit joints) to that chain's points.
ResolvedChain preset_chain(std::size_t leg, const ChainSpec& spec, const std::vector<std::string>& chain_labels,
                           const Trial& trial, const ChainOrigin& origin) {
  ChainSpec with_joints = spec;
  with_joints.joints.clear();
  for (const auto& l : chain_labels) with_joints.joints.push_back(JointRef{std::nullopt, l});
  return resolve_chain(leg == 0 ? "left" : "right", with_joints, trial.labels, origin, trial.source);
}

bool has_joints(const std::optional<ChainSpec>& spec) { return spec && !spec->joints.empty(); }

}  // namespace

std::string preset_name(const std::string& schema_name) {
  if (schema_name == "plugin-gait") return "plug-in-gait";
  if (schema_name == "optitrack-baseline") return "optitrack";
  return schema_name;
}

std::string schema_markerset_name(const std::string& preset) {
  if (preset == "plug-in-gait") return "plugin-gait";
  if (preset == "optitrack") return "optitrack-baseline";
  return preset;
}

CalibrationWindow calibration_window(const CalibrationSpec& spec) {
  CalibrationWindow w;
  if (spec.kind == CalibrationKind::Frames) {
    w.mode = CalibrationWindow::Mode::Frames;
    w.frames = spec.frames;
  } else if (spec.kind == CalibrationKind::Seconds) {
    w.mode = CalibrationWindow::Mode::Seconds;
    w.seconds = spec.seconds;
  }
  return w;
}

std::string detection_failure(const ChainConfig& config, const Trial& trial) {
  try {
    (void)detect_marker_set(trial.labels, needs_of(config));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

ChainConfig resolve_model(const ChainConfig& config, std::span<const std::string> labels, std::string* why) {
  ChainConfig c = config;
  std::string note;
  if (c.model == "auto") {
    const bool thesis_only = c.variant != "auto" || has_joints(c.left) || has_joints(c.right) || has_constraints(c);
    auto fits = [&](MarkerNeeds needs) {
      if (thesis_only) return false;
      try {
        if (c.markerset == "auto") {
          (void)detect_marker_set(labels, needs);
        } else {
          (void)resolve_marker_set(marker_set_preset(preset_name(c.markerset)), labels, needs);
        }
        return true;
      } catch (const std::invalid_argument&) {
        return false;  // the next model down: the thesis model with the prior needs the chain only
      }
    };
    if (fits(MarkerNeeds::Tracked)) {
      c.model = "tracked";
      note = "model auto: tracked (its pelvis, foot and knee markers are in the labels)";
    } else if (fits(MarkerNeeds::Cluster)) {
      c.model = "cluster";
      note = "model auto: cluster (no knee and foot markers for the tracked model; pelvis, thigh, shank and foot "
             "clusters are in the labels)";
    } else {
      c.model = "thesis";
      const char* because = c.variant != "auto"        ? "a thesis variant was given"
                            : has_constraints(c)       ? "joint constraints were given"
                            : has_joints(c.left)       ? "explicit chains were given"
                                                       : "no pelvis and foot clusters for the tracked model, no segment clusters";
      // The prior is the most accurate thesis variant (docs/accuracy.md); constraints imply the
      // constrained one (below).
      if (c.variant == "auto" && !has_constraints(c)) c.variant = "prior";
      note = std::string("model auto: thesis (") + because + ")";
    }
  }
  // The thesis's own default (tracked ignores the variant); constraints imply the constrained one.
  if (c.variant == "auto") c.variant = has_constraints(c) ? "constrained" : "unconstrained";
  if (why != nullptr) *why = note;
  return c;
}

std::optional<LegSetup> make_leg_setup(const ChainConfig& given, const Trial& trial,
                                       const Trial* calibration_trial,
                                       const std::array<ChainOrigin, 2>& origins) {
  LegSetup s;
  const ChainConfig config = resolve_model(given, trial.labels, &s.model_note);
  s.model_name = config.model;
  s.variant_name = config.variant;
  s.model.model = parse_leg_model(config.model);
  s.model.variant = parse_thesis_variant(config.variant);
  s.model.algorithm = config.algorithm;
  s.model.solver.tolerance = config.solver.tolerance_m;
  s.model.solver.max_iterations = config.solver.max_iterations;
  s.model.solver.deadline_us = config.solver.deadline_us;
  s.options.window = calibration_window(config.calibration);
  s.options.calibration_trial = calibration_trial;
  const bool explicit_chains = has_joints(config.left) && has_joints(config.right);
  if (has_joints(config.left) != has_joints(config.right)) {
    throw std::invalid_argument(std::string("both chains are needed: --joints-") +
                                (has_joints(config.left) ? "right" : "left") + " is missing");
  }
  LegMarkerSet set;
  if (explicit_chains) {
    if (config.model != "thesis") throw std::invalid_argument("--joints-left/--joints-right apply to --model thesis only");
    const ResolvedChain left = resolve_chain("left", *config.left, trial.labels, origins[0], trial.source);
    const ResolvedChain right = resolve_chain("right", *config.right, trial.labels, origins[1], trial.source);
    set = explicit_marker_set(spec_of(trial, left), spec_of(trial, right));
    s.markerset = "explicit";
    s.model.limits = {limits_of(left), limits_of(right)};
  } else if (config.markerset == "auto") {
    std::optional<DetectedMarkerSet> found;
    try {
      found = detect_marker_set(trial.labels, needs_of(config));
    } catch (const std::invalid_argument&) {
      return std::nullopt;
    }
    set = found->set;
    s.markerset = schema_markerset_name(set.name);
    s.markerset_note = found->reason;
  } else {
    set = marker_set_preset(preset_name(config.markerset));
    s.markerset = config.markerset;
  }
  s.chain_labels = chain_labels_of(set, trial);
  if (!explicit_chains && has_constraints(config)) {
    if (config.model != "thesis") throw std::invalid_argument("joint constraints apply to --model thesis only");
    const std::array<const std::optional<ChainSpec>*, 2> specs{&config.left, &config.right};
    for (std::size_t leg = 0; leg < 2; ++leg) {
      if (*specs[leg] && !(*specs[leg])->constraints.empty()) {
        s.model.limits[leg] = limits_of(preset_chain(leg, **specs[leg], s.chain_labels[leg], trial, origins[leg]));
      }
    }
  }
  s.model.explicit_set = set;
  return s;
}

}  // namespace legik
