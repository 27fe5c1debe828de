#include "server/leg_solver_setup.hpp"

#include <optional>
#include <stdexcept>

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

}  // namespace legik::server
