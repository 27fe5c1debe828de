#pragma once

// The chain schema shared by `legik solve --config` and legikd: which marker set, model, variant
// and algorithm to run, which points form each leg's chain (in the order given, never re-sorted),
// per-joint angle limits, the calibration window and the solver options.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace legik {

//! A joint as the user names it: a 0-based point index (as `legik inspect` lists them) or a label.
struct JointRef {
  std::optional<std::size_t> index;  //!< set for an index, empty for a label
  std::string label;                 //!< the label when `index` is empty

  //! "3" or "LKNE": how the user wrote it (for messages).
  [[nodiscard]] std::string text() const;
  friend bool operator==(const JointRef&, const JointRef&) = default;
};

//! The thesis's four-angle limit of one joint, in degrees (each within [0, 180]).
struct JointConstraint {
  JointRef joint;
  double up_deg = 0.0;
  double down_deg = 0.0;
  double left_deg = 0.0;
  double right_deg = 0.0;
  friend bool operator==(const JointConstraint&, const JointConstraint&) = default;
};

//! One leg's chain: joints from root to tip in the user's order, plus optional per-joint limits.
struct ChainSpec {
  std::vector<JointRef> joints;
  std::vector<JointConstraint> constraints;
};

enum class CalibrationKind {
  Default,  ///< whatever the model uses when nothing is said
  Frames,   ///< the first `frames` frames of the trial
  Seconds,  ///< the first `seconds` seconds of the trial
  Trial,    ///< a separate (static) trial file
};

//! Where segment lengths come from; its frames are excluded from every metric.
struct CalibrationSpec {
  CalibrationKind kind = CalibrationKind::Default;
  std::size_t frames = 0;
  double seconds = 0.0;
  std::string trial;  //!< path of the calibration trial (relative paths as given)
};

struct SolverSettings {
  double tolerance_m = 1e-4;  //!< metres: tip residual that counts as converged
  int max_iterations = 30;
  //! Wall-time budget of one leg solve in microseconds (SolverOptions::deadline_us); 0 = none.
  //! Not a config key: legikd sets it from budget_us (server/leg_solver_setup.hpp).
  double deadline_us = 0.0;
};

struct ChainConfig {
  std::string markerset = "auto";        //!< auto | plugin-gait | optitrack-baseline | rizzoli | ...
  //! auto | thesis | tracked | cluster. auto: the most accurate model the labels allow
  //! (resolve_model in config/leg_setup.hpp): tracked where its markers exist, else the
  //! segment-cluster model where thigh, shank and foot clusters exist, else the thesis model with
  //! the prior.
  std::string model = "auto";
  //! auto | unconstrained | sacrum | constrained | prior (thesis model only). auto: the
  //! thesis's own default (unconstrained) under --model thesis, the prior under --model auto.
  std::string variant = "auto";
  std::string algorithm = "fabrik";      //!< fabrik | ccd | analytic | lsq
  std::optional<ChainSpec> left;
  std::optional<ChainSpec> right;
  CalibrationSpec calibration;
  SolverSettings solver;
};

//! The accepted names, in documentation order.
[[nodiscard]] const std::vector<std::string_view>& markerset_names();
//! True for a --markerset / "markerset" value naming a user protocol file (ends in ".json").
[[nodiscard]] bool is_protocol_file(std::string_view markerset);
[[nodiscard]] const std::vector<std::string_view>& model_names();
[[nodiscard]] const std::vector<std::string_view>& variant_names();
[[nodiscard]] const std::vector<std::string_view>& algorithm_names();

//! "LKNE" -> label, "3" -> index 3. Throws std::invalid_argument for an empty string.
[[nodiscard]] JointRef parse_joint_ref(std::string_view text);

//! Builds a ChainConfig from parsed JSON. Unknown keys, wrong types and bad values throw
//! legik::ConfigError whose path is the JSON pointer of the offending value.
[[nodiscard]] ChainConfig chain_config_from_json(const nlohmann::json& j);
//! The inverse of chain_config_from_json (round-trips every field).
[[nodiscard]] nlohmann::json to_json(const ChainConfig& config);

//! Checks cross-field rules (chain length, constraints naming joints of their chain, angle
//! ranges); throws ConfigError with `where` + the field path, e.g. "/chains/left/joints".
void validate(const ChainConfig& config);

}  // namespace legik
