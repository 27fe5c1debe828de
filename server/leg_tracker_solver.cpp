#include "server/leg_tracker_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "solver/leg_model.hpp"
#include "solver/marker_sets.hpp"

namespace legik::server {
namespace {

std::size_t live_capacity(const LiveCalibration& live) {
  const double frames = live.frames > 0 ? static_cast<double>(live.frames)
                                        : std::ceil(live.seconds * live.rate_hz);
  if (!(frames >= 10.0) || frames > static_cast<double>(kMaxLiveCalibrationFrames)) {
    throw std::invalid_argument(fmt::format(
        "live calibration needs 10 .. {} frames, got {} ({} s at {} Hz)", kMaxLiveCalibrationFrames,
        frames, live.seconds, live.rate_hz));
  }
  return static_cast<std::size_t>(frames);
}

}  // namespace

struct LegTrackerSolver::Impl {
  Impl(const LegModelConfig& config, std::span<const std::string> labels)
      : tracker(config, labels) {}
  LegTracker tracker;
  FrameResult result;
  // Live calibration: a Trial whose marker storage is allocated once, frames appended in place.
  Trial buffer;
  std::size_t capacity = 0;
  std::vector<std::size_t> required;  //!< stream indices that must be visible in a buffered frame
  std::size_t failures = 0;
};

LegTrackerSolver::LegTrackerSolver(const LegModelConfig& config, std::span<const std::string> labels,
                                   const Trial& calibration, const CalibrationWindow& window)
    : impl_(std::make_unique<Impl>(config, labels)) {
  const CalibrationSummary s = impl_->tracker.calibrate(calibration, window);
  if (!s.note.empty()) spdlog::info("calibration: {}", s.note);
  describe_chains(config, labels);
}

LegTrackerSolver::LegTrackerSolver(const LegModelConfig& config, std::span<const std::string> labels,
                                   const LiveCalibration& live)
    : impl_(std::make_unique<Impl>(config, labels)) {
  Impl& m = *impl_;
  m.capacity = live_capacity(live);
  m.required = m.tracker.calibration_markers(labels);
  m.buffer.source = live.source;
  m.buffer.format = "live";
  m.buffer.labels.assign(labels.begin(), labels.end());
  m.buffer.rate = live.rate_hz;
  m.buffer.first_frame = 0;
  m.buffer.units = "m";
  m.buffer.markers.assign(m.capacity * labels.size(), Marker::missing());
  describe_chains(config, labels);
}

void LegTrackerSolver::describe_chains(const LegModelConfig& config, std::span<const std::string> labels) {
  const auto& layouts = impl_->tracker.layouts();
  for (std::size_t leg = 0; leg < 2; ++leg) {
    const LegLayout& layout = layouts[leg];
    ChainInfo info;
    info.name = leg == 0 ? "left" : "right";
    info.model = std::string(to_string(config.model));
    info.algorithm = config.algorithm;
    info.variant = std::string(to_string(config.variant));
    info.markerset = impl_->tracker.marker_set().name;
    // A joint that is a marker is published under the stream's own label and measured against
    // it; any other joint is "<chain>.<role>" with no measurement.
    const LegMarkerNames& names = impl_->tracker.marker_set().legs[leg];
    const bool sacrum = config.variant == ThesisVariant::Sacrum;
    for (std::size_t j = 0; j < layout.joint_names.size() && j < kMaxChainJoints; ++j) {
      const std::string& role = layout.joint_names[j];
      std::string marker;
      // The sacrum variant's root and the heel-less chain's regressed hip centre are no marker.
      const bool computed_root = j == 0 && (sacrum || impl_->tracker.marker_set().hip_regression);
      if (config.model == LegModelKind::Thesis && j < names.chain.size() && !computed_root) {
        marker = names.chain[j];
      }
      std::size_t point = kNoMarker;
      for (std::size_t p = 0; p < layout.point_names.size(); ++p) {
        if (layout.point_names[p] != role || p >= layout.point_markers.size()) continue;
        if (marker.empty()) marker = layout.point_markers[p];
        point = p;
        break;
      }
      // The model's estimate of this joint's marker: the thesis model's points are its joints,
      // the tracked model's knee marker is the chain's knee moved by the calibrated offset.
      estimate_index_[leg].push_back(point);
      const std::size_t idx = marker.empty() ? kNoMarker : find_label(labels, marker);
      info.joints.push_back(idx == kNoMarker ? info.name + "." + role : labels[idx]);
      info.roles.push_back(role);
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

bool LegTrackerSolver::calibrated() const noexcept { return impl_->tracker.calibrated(); }
std::size_t LegTrackerSolver::calibration_frames() const noexcept { return impl_->buffer.frame_count; }
std::size_t LegTrackerSolver::calibration_frames_needed() const noexcept { return impl_->capacity; }
std::size_t LegTrackerSolver::calibration_failures() const noexcept { return impl_->failures; }

// Appends the frame when every required marker is visible; calibrates once the buffer is full.
// Calibration allocates (once); a failure logs why and starts collecting again.
void LegTrackerSolver::collect(std::span<const Marker> markers) noexcept {
  Impl& m = *impl_;
  if (markers.size() != m.buffer.labels.size()) return;
  for (std::size_t i : m.required) {
    if (i >= markers.size() || !markers[i].valid()) return;
  }
  std::copy(markers.begin(), markers.end(), m.buffer.frame(m.buffer.frame_count).begin());
  if (++m.buffer.frame_count < m.capacity) return;
  CalibrationWindow whole;
  whole.mode = CalibrationWindow::Mode::WholeTrial;
  try {
    const CalibrationSummary s = m.tracker.calibrate(m.buffer, whole);
    spdlog::info("live calibration done: {} frames ({:.1f} s), {} pose-prior samples", s.frames_used,
                 static_cast<double>(s.frames_used) / m.buffer.rate, s.prior_samples);
    if (!s.note.empty()) spdlog::info("calibration: {}", s.note);
  } catch (const std::exception& e) {
    ++m.failures;
    spdlog::warn("live calibration failed ({}); collecting again", e.what());
  }
  m.buffer.frame_count = 0;
}

void LegTrackerSolver::publish_calibrating(std::span<const Marker> markers,
                                           std::vector<ChainFrame>& out) const noexcept {
  const std::size_t n = std::min<std::size_t>(out.size(), 2);
  for (std::size_t leg = 0; leg < n; ++leg) {
    ChainFrame& c = out[leg];
    c.joint_count = chains_[leg].joints.size();
    c.status = SolveStatus::InvalidInput;
    c.calibrating = true;
    c.calibration_frames = static_cast<std::uint32_t>(impl_->buffer.frame_count);
    c.calibration_needed = static_cast<std::uint32_t>(impl_->capacity);
    c.iterations = 0;
    c.residual_m = 0.0;
    c.solve_us = 0.0;
    for (std::size_t j = 0; j < c.joint_count; ++j) {
      const std::size_t idx = measured_index_[leg][j];
      c.measured[j] = idx < markers.size() ? to_vec(markers[idx])
                                           : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
      c.estimate[j] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  }
}

void LegTrackerSolver::solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept {
  if (!impl_->tracker.calibrated()) {
    if (impl_->capacity > 0) collect(markers);
    if (!impl_->tracker.calibrated()) {
      publish_calibrating(markers, out);
      return;
    }
  }
  impl_->tracker.solve(markers, impl_->result);
  const std::size_t n = std::min<std::size_t>(out.size(), 2);
  for (std::size_t leg = 0; leg < n; ++leg) {
    const LegResult& r = impl_->result.legs[leg];
    ChainFrame& c = out[leg];
    c.joint_count = std::min(chains_[leg].joints.size(), r.joint_count);
    c.status = r.status;
    c.calibrating = false;
    c.iterations = r.iterations;
    c.residual_m = r.residual;
    c.solve_us = r.solve_us;
    for (std::size_t j = 0; j < c.joint_count; ++j) {
      c.pos[j] = r.joints[j];
      const std::size_t p = estimate_index_[leg][j];
      c.estimate[j] = p < r.point_count ? r.estimated[p]
                                        : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
      const std::size_t idx = measured_index_[leg][j];
      c.measured[j] = idx < markers.size() ? to_vec(markers[idx])
                                           : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  }
}

void LegTrackerSolver::reset() noexcept { impl_->tracker.reset(); }

void LegTrackerSolver::warm(std::span<const Marker> markers, std::vector<ChainFrame>& scratch) noexcept {
  if (!impl_->tracker.calibrated()) return;
  // solve() writes the tracker's result in full before it reads it: only the tracker's own
  // per-frame state needs keeping.
  impl_->tracker.save_state();
  solve(markers, scratch);
  impl_->tracker.restore_state();
}

}  // namespace legik::server
