#include "server/leg_solver_setup.hpp"

#include <optional>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "config/config_error.hpp"
#include "config/leg_setup.hpp"
#include "solver/leg_model.hpp"

namespace legik::server {

std::unique_ptr<FrameSolver> make_leg_solver(const ChainConfig& chains, const Trial& stream,
                                             const LiveCalibration* live, std::string& description) {
  const std::array<ChainOrigin, 2> origins{
      ChainOrigin{"/chains/left/joints", "/chains/left/constraints"},
      ChainOrigin{"/chains/right/joints", "/chains/right/constraints"}};
  std::optional<Trial> calibration_trial;
  if (chains.calibration.kind == CalibrationKind::Trial) {
    calibration_trial = load_trial(chains.calibration.trial);
  }
  const auto setup = make_leg_setup(chains, stream, calibration_trial ? &*calibration_trial : nullptr, origins);
  if (!setup) {
    throw ConfigError("/markerset", "no chains given and no known marker set in " + stream.source +
                                        " (" + detection_failure(chains, stream) + ")");
  }
  std::unique_ptr<LegTrackerSolver> solver;
  if (calibration_trial) {
    solver = std::make_unique<LegTrackerSolver>(setup->model, stream.labels, *calibration_trial,
                                                setup->options.window);
  } else if (live != nullptr) {
    LiveCalibration l = *live;
    if (chains.calibration.kind == CalibrationKind::Seconds) l.seconds = chains.calibration.seconds;
    if (chains.calibration.kind == CalibrationKind::Frames) l.frames = chains.calibration.frames;
    solver = std::make_unique<LegTrackerSolver>(setup->model, stream.labels, l);
  } else {
    solver = std::make_unique<LegTrackerSolver>(setup->model, stream.labels, stream, setup->options.window);
  }
  description = setup->markerset_note.empty() ? setup->markerset
                                              : setup->markerset + " (" + setup->markerset_note + ")";
  if (description.empty()) description = solver->marker_set_description();
  return solver;
}

SubjectSolverFactory leg_solver_factory(ChainConfig chains, const LiveCalibration* live, ResolvedModels* resolved,
                                        std::map<std::string, ChainConfig> own) {
  return [chains = std::move(chains), live, resolved, own = std::move(own)](
             const Trial& subject, const std::string& name, std::string& note) {
    if (resolved != nullptr) {
      if (const auto it = resolved->find(name); it != resolved->end()) {
        ChainConfig kept = it->second;
        kept.algorithm = chains.algorithm;
        kept.variant = chains.variant;
        return make_leg_solver(kept, subject, live, note);
      }
    }
    std::string model_note;
    const auto listed = own.find(name);
    const ChainConfig resolved_config =
        resolve_model(listed != own.end() ? listed->second : chains, subject.labels, &model_note);
    if (!model_note.empty()) spdlog::info("{}{}", name.empty() ? std::string() : "subject " + name + ": ", model_note);
    auto solver = make_leg_solver(resolved_config, subject, live, note);
    if (resolved != nullptr) resolved->insert_or_assign(name, resolved_config);
    return solver;
  };
}

}  // namespace legik::server
