#include "tools/chain_options.hpp"

#include <algorithm>
#include <vector>

#include "config/config_error.hpp"
#include "config/load_config.hpp"
#include "config/thesis_syntax.hpp"
#include "tools/commands.hpp"

namespace legik::cli {
namespace {

void apply_chain(std::optional<ChainSpec>& chain, const std::string& joints, const std::string& constraints,
                 const char* joints_option, const char* constraints_option) {
  if (!joints.empty()) {
    ChainSpec spec;
    spec.joints = parse_joint_list(joints, joints_option);
    if (chain && constraints.empty()) spec.constraints = chain->constraints;
    chain = spec;
  }
  if (!constraints.empty()) {
    if (!chain) chain = ChainSpec{};
    chain->constraints = parse_joint_constraints(constraints, constraints_option);
  }
}

}  // namespace

void add_chain_options(CLI::App& cmd, ChainOptions& o) {
  cmd.add_option("--config", o.config_file, "JSON chain configuration (see config/examples/lower_body.json)")
      ->check(CLI::ExistingFile);
  const CLI::Validator markerset(
      [](std::string& v) -> std::string {
        const auto& names = markerset_names();
        if (is_protocol_file(v) || std::find(names.begin(), names.end(), v) != names.end()) return {};
        std::string known;
        for (std::string_view n : names) known += (known.empty() ? "" : ", ") + std::string(n);
        return "unknown marker set '" + v + "' (known: " + known + ", or a protocol file NAME.json)";
      },
      "NAME|FILE.json");
  cmd.add_option("--markerset", o.markerset,
                 "auto (default) | a protocol of config/marker_sets (plugin-gait, optitrack-baseline, rizzoli, "
                 "helen-hayes, bts-davis, ...) | a protocol file FILE.json")
      ->check(markerset);
  cmd.add_option("--joints-left", o.joints_left,
                 "left chain, root first, in this order: {j;j;j;j} (j = 0-based point index or label)");
  cmd.add_option("--joints-right", o.joints_right, "right chain: {j;j;j;j}");
  cmd.add_option("--joints-constraints-left", o.constraints_left,
                 "left limits in degrees: {j->[up,down,left,right];...}");
  cmd.add_option("--joints-constraints-right", o.constraints_right, "right limits: {j->[up,down,left,right];...}");
  auto* frames = cmd.add_option("--calibration-frames", o.calibration_frames,
                                "segment lengths from the first N frames (excluded from the metrics)")
                     ->check(CLI::Range(std::size_t{1}, std::size_t{100'000'000}));
  auto* seconds = cmd.add_option("--calibration-seconds", o.calibration_seconds,
                                 "segment lengths from the first S seconds (excluded from the metrics)")
                      ->check(CLI::PositiveNumber);
  auto* trial = cmd.add_option("--calibration-trial", o.calibration_trial,
                               "segment lengths from a separate (static) trial")
                    ->check(CLI::ExistingFile);
  frames->excludes(seconds)->excludes(trial);
  seconds->excludes(trial);
}

ChainConfig make_chain_config(const ChainOptions& o) {
  ChainConfig c;
  if (!o.config_file.empty()) {
    try {
      c = load_chain_config(o.config_file);
    } catch (const ConfigError& e) {
      throw UsageError("--config " + o.config_file + ": " + e.what());
    }
  }
  if (!o.markerset.empty()) c.markerset = o.markerset;
  apply_chain(c.left, o.joints_left, o.constraints_left, "--joints-left", "--joints-constraints-left");
  apply_chain(c.right, o.joints_right, o.constraints_right, "--joints-right", "--joints-constraints-right");
  if (o.calibration_frames) {
    c.calibration = {CalibrationKind::Frames, *o.calibration_frames, 0.0, {}};
  } else if (o.calibration_seconds) {
    c.calibration = {CalibrationKind::Seconds, 0, *o.calibration_seconds, {}};
  } else if (!o.calibration_trial.empty()) {
    c.calibration = {CalibrationKind::Trial, 0, 0.0, o.calibration_trial};
  }
  return c;
}

std::array<ChainOrigin, 2> chain_origins(const ChainOptions& o) {
  std::array<ChainOrigin, 2> out;
  const std::array<const std::string*, 4> given{&o.joints_left, &o.constraints_left, &o.joints_right,
                                                &o.constraints_right};
  for (std::size_t leg = 0; leg < 2; ++leg) {
    const std::string side = leg == 0 ? "left" : "right";
    const std::string file = "--config " + o.config_file + ": /chains/" + side;
    out[leg].joints = given[2 * leg]->empty() ? file + "/joints" : "--joints-" + side;
    out[leg].constraints = given[2 * leg + 1]->empty() ? file + "/constraints" : "--joints-constraints-" + side;
  }
  return out;
}

bool has_explicit_chains(const ChainConfig& c) {
  return c.left && !c.left->joints.empty() && c.right && !c.right->joints.empty();
}

}  // namespace legik::cli
