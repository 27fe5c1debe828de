#include "server/leg_solver_setup.hpp"

#include "config/config_error.hpp"
#include "server/leg_tracker_solver.hpp"
#include "solver/leg_model.hpp"

namespace legik::server {
namespace {

// The chain schema's marker-set names -> the leg models' preset names.
std::string preset_for(const std::string& name) {
  if (name == "plugin-gait") return "plug-in-gait";
  if (name == "optitrack-baseline") return "optitrack";
  return name;  // "auto", "rizzoli"
}

std::string joint_spec(const ChainSpec& chain) {
  std::string out;
  for (const JointRef& j : chain.joints) out += (out.empty() ? "" : ";") + j.text();
  return out;
}

CalibrationWindow window_for(const CalibrationSpec& c) {
  CalibrationWindow w;
  if (c.kind == CalibrationKind::Frames) {
    w.mode = CalibrationWindow::Mode::Frames;
    w.frames = c.frames;
  } else if (c.kind == CalibrationKind::Seconds) {
    w.mode = CalibrationWindow::Mode::Seconds;
    w.seconds = c.seconds;
  }
  return w;
}

}  // namespace

std::unique_ptr<FrameSolver> make_leg_solver(const ChainConfig& chains, const Trial& trial,
                                             std::string& description) {
  LegModelConfig config;
  config.model = parse_leg_model(chains.model);
  config.variant = parse_thesis_variant(chains.variant);
  config.algorithm = chains.algorithm;
  config.solver.tolerance = chains.solver.tolerance_m;
  config.solver.max_iterations = chains.solver.max_iterations;
  config.marker_set = preset_for(chains.markerset);
  if (chains.left || chains.right) {
    if (!chains.left || !chains.right) {
      throw ConfigError("/chains", "legikd needs both chains (left and right) when one is given");
    }
    if (!chains.left->constraints.empty() || !chains.right->constraints.empty()) {
      throw ConfigError("/chains", "per-joint constraints are not supported by legikd yet "
                                   "(the constrained variant uses the thesis's Table 2 limits)");
    }
    config.explicit_set = explicit_marker_set(joint_spec(*chains.left), joint_spec(*chains.right));
  }
  if (chains.calibration.kind == CalibrationKind::Trial) {
    throw ConfigError("/calibration/trial", "a separate calibration trial is not supported by legikd yet");
  }
  // The tracker calibrates from the stream's own recording (the auto or configured window).
  auto solver = std::make_unique<LegTrackerSolver>(config, trial, window_for(chains.calibration));
  description = solver->marker_set_description();
  return solver;
}

}  // namespace legik::server
