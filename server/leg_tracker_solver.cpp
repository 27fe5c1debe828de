#include "server/leg_tracker_solver.hpp"

#include <algorithm>
#include <limits>

#include "solver/leg_model.hpp"
#include "solver/marker_sets.hpp"

namespace legik::server {
namespace {

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// Exact label first, else the leg models' normalized match ("Subject:L.ASI" == "LASI"); a
// 0-based index written in decimal (explicit chains) is taken as is.
std::size_t find_label(std::span<const std::string> labels, const std::string& name) {
  const auto it = std::find(labels.begin(), labels.end(), name);
  if (it != labels.end()) return static_cast<std::size_t>(it - labels.begin());
  if (!name.empty() && std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    const auto k = std::stoull(name);
    return k < labels.size() ? static_cast<std::size_t>(k) : kNone;
  }
  const std::string key = normalize_label(name);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (normalize_label(labels[i]) == key) return i;
  }
  return kNone;
}

}  // namespace

struct LegTrackerSolver::Impl {
  Impl(const LegModelConfig& config, std::span<const std::string> labels)
      : tracker(config, labels) {}
  LegTracker tracker;
  FrameResult result;
};

LegTrackerSolver::LegTrackerSolver(const LegModelConfig& config, const Trial& trial,
                                   const CalibrationWindow& window)
    : impl_(std::make_unique<Impl>(config, trial.labels)) {
  const std::span<const std::string> labels = trial.labels;
  (void)impl_->tracker.calibrate(trial, window);
  const auto& layouts = impl_->tracker.layouts();
  for (std::size_t leg = 0; leg < 2; ++leg) {
    const LegLayout& layout = layouts[leg];
    ChainInfo info;
    info.name = leg == 0 ? "left" : "right";
    info.model = std::string(to_string(config.model));
    info.algorithm = config.algorithm;
    info.variant = std::string(to_string(config.variant));
    // A joint that is a marker is published under the stream's own label and measured against
    // it; any other joint is "<chain>.<role>" with no measurement.
    const LegMarkerNames& names = impl_->tracker.marker_set().legs[leg];
    const bool sacrum = config.variant == ThesisVariant::Sacrum;
    for (std::size_t j = 0; j < layout.joint_names.size() && j < kMaxChainJoints; ++j) {
      const std::string& role = layout.joint_names[j];
      std::string marker;
      if (config.model == LegModelKind::Thesis && j < names.chain.size() && !(sacrum && j == 0)) {
        marker = names.chain[j];
      }
      for (std::size_t p = 0; marker.empty() && p < layout.point_names.size(); ++p) {
        if (layout.point_names[p] == role && p < layout.point_markers.size()) marker = layout.point_markers[p];
      }
      const std::size_t idx = marker.empty() ? kNone : find_label(labels, marker);
      info.joints.push_back(idx == kNone ? info.name + "." + role : labels[idx]);
      measured_index_[leg].push_back(idx);
    }
    if (!info.joints.empty()) info.inputs = {info.joints.front(), info.joints.back()};
    chains_.push_back(std::move(info));
  }
}

LegTrackerSolver::~LegTrackerSolver() = default;

const std::string& LegTrackerSolver::marker_set_description() const noexcept {
  return impl_->tracker.marker_set_description();
}

void LegTrackerSolver::solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept {
  impl_->tracker.solve(markers, impl_->result);
  const std::size_t n = std::min<std::size_t>(out.size(), 2);
  for (std::size_t leg = 0; leg < n; ++leg) {
    const LegResult& r = impl_->result.legs[leg];
    ChainFrame& c = out[leg];
    c.joint_count = std::min(chains_[leg].joints.size(), r.joint_count);
    c.status = r.status;
    c.iterations = r.iterations;
    c.residual_m = r.residual;
    c.solve_us = r.solve_us;
    for (std::size_t j = 0; j < c.joint_count; ++j) {
      c.pos[j] = r.joints[j];
      const std::size_t idx = measured_index_[leg][j];
      c.measured[j] = idx < markers.size() ? to_vec(markers[idx])
                                           : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  }
}

void LegTrackerSolver::reset() noexcept { impl_->tracker.reset(); }

}  // namespace legik::server
