#include "solver/leg_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "solver/leg_model_impl.hpp"

namespace legik {
namespace {

const std::vector<std::string_view>& variant_names() {
  static const std::vector<std::string_view> names{"unconstrained", "sacrum", "constrained",
                                                   "prior"};
  return names;
}

bool frame_visible(const Trial& trial, std::size_t f, std::span<const std::size_t> markers) {
  const std::span<const Marker> frame = trial.frame(f);
  return std::all_of(markers.begin(), markers.end(), [&](std::size_t i) {
    return i < frame.size() && frame[i].valid();
  });
}

}  // namespace

LegModelKind parse_leg_model(std::string_view name) {
  if (name == "thesis") return LegModelKind::Thesis;
  if (name == "tracked") return LegModelKind::Tracked;
  if (name == "cluster") return LegModelKind::Cluster;
  throw std::invalid_argument("unknown leg model '" + std::string(name) +
                              "' (known: thesis, tracked, cluster)");
}

ThesisVariant parse_thesis_variant(std::string_view name) {
  const auto& names = variant_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<ThesisVariant>(i);
  }
  throw std::invalid_argument("unknown thesis variant '" + std::string(name) +
                              "' (known: unconstrained, sacrum, constrained, prior)");
}

PoleSource parse_pole_source(std::string_view name) {
  if (name == "foot") return PoleSource::Foot;
  if (name == "pelvis") return PoleSource::Pelvis;
  if (name == "both") return PoleSource::Both;
  if (name == "regression") return PoleSource::Regression;
  if (name == "all") return PoleSource::All;
  throw std::invalid_argument("unknown pole source '" + std::string(name) +
                              "' (known: foot, pelvis, both, regression, all)");
}

std::string_view to_string(LegModelKind k) noexcept {
  switch (k) {
    case LegModelKind::Thesis: return "thesis";
    case LegModelKind::Tracked: return "tracked";
    case LegModelKind::Cluster: return "cluster";
  }
  return "unknown";
}
std::string_view to_string(ThesisVariant v) noexcept {
  return variant_names()[static_cast<std::size_t>(v)];
}
std::string_view to_string(PoleSource p) noexcept {
  switch (p) {
    case PoleSource::Foot: return "foot";
    case PoleSource::Pelvis: return "pelvis";
    case PoleSource::Both: return "both";
    case PoleSource::Regression: return "regression";
    case PoleSource::All: return "all";
  }
  return "unknown";
}
const std::vector<std::string_view>& thesis_variant_names() { return variant_names(); }

std::vector<JointLimit> thesis_table2_limits(std::size_t joint_count) {
  const JointLimit ten{true, 10.0, 10.0, 10.0, 10.0};
  const JointLimit knee{true, 30.0, 30.0, 1.0, 1.0};
  const JointLimit tip{true, 0.0, 0.0, 0.0, 0.0};
  std::vector<JointLimit> out(joint_count, ten);
  if (joint_count >= 3) out[joint_count - 3] = knee;
  out[joint_count - 1] = tip;
  return out;
}

std::vector<JointLimit> parse_joint_limits(std::string_view spec, std::size_t joint_count) {
  std::vector<JointLimit> out(joint_count);
  std::size_t pos = 0;
  while (pos < spec.size()) {
    std::size_t end = spec.find(';', pos);
    if (end == std::string_view::npos) end = spec.size();
    const std::string entry(spec.substr(pos, end - pos));
    pos = end + 1;
    if (entry.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string who = "joint limit '" + entry + "': ";
    std::size_t joint = 0;
    std::array<double, 4> a{};
    char tail = 0;
    const int n = std::sscanf(entry.c_str(), " %zu -> [ %lf , %lf , %lf , %lf ] %c", &joint, &a[0],
                              &a[1], &a[2], &a[3], &tail);
    if (n != 5) throw std::invalid_argument(who + "expected <joint>->[up,down,left,right]");
    if (joint >= joint_count) {
      throw std::invalid_argument(who + "joint " + std::to_string(joint) + " is not in a chain of " +
                                  std::to_string(joint_count) + " joints");
    }
    for (double v : a) {
      if (!(v >= 0.0 && v <= 180.0)) {
        throw std::invalid_argument(who + "angles must be within [0, 180] degrees");
      }
    }
    out[joint] = {true, a[0], a[1], a[2], a[3]};
  }
  return out;
}

WindowFrames select_calibration_frames(const Trial& trial, std::span<const std::size_t> markers,
                                       const CalibrationWindow& window, std::size_t min_frames) {
  const double rate = trial.rate > 0.0 ? trial.rate : 1.0;
  std::vector<std::size_t> visible;
  for (std::size_t f = 0; f < trial.frame_count; ++f) {
    if (frame_visible(trial, f, markers)) visible.push_back(f);
  }
  std::size_t take = visible.size();
  std::size_t limit_frame = trial.frame_count;
  switch (window.mode) {
    case CalibrationWindow::Mode::Auto: {
      if (!(window.fraction > 0.0 && window.fraction <= 1.0)) {
        throw std::invalid_argument("calibration window fraction must be in (0, 1], got " +
                                    std::to_string(window.fraction));
      }
      take = static_cast<std::size_t>(std::floor(window.fraction * visible.size()));
      if (window.max_seconds > 0.0) {
        take = std::min(take, static_cast<std::size_t>(std::floor(window.max_seconds * rate)));
      }
      break;
    }
    case CalibrationWindow::Mode::Frames: take = std::min(take, window.frames); break;
    case CalibrationWindow::Mode::Seconds:
      if (!(window.seconds > 0.0)) {
        throw std::invalid_argument("calibration window seconds must be positive");
      }
      limit_frame = std::min(trial.frame_count,
                             static_cast<std::size_t>(std::ceil(window.seconds * rate)));
      break;
    case CalibrationWindow::Mode::WholeTrial: break;
  }
  WindowFrames out;
  for (std::size_t f : visible) {
    if (out.frames.size() >= take || f >= limit_frame) break;
    out.frames.push_back(f);
  }
  out.end = window.mode == CalibrationWindow::Mode::WholeTrial ? trial.frame_count
            : window.mode == CalibrationWindow::Mode::Seconds  ? limit_frame
            : out.frames.empty()                               ? 0
                                                               : out.frames.back() + 1;
  if (out.frames.size() < min_frames) {
    throw std::invalid_argument(
        "calibration window of '" + trial.source + "' has " + std::to_string(out.frames.size()) +
        " frames in which every marker of the model is visible (" +
        std::to_string(visible.size()) + " in the whole trial); at least " +
        std::to_string(min_frames) + " are needed");
  }
  return out;
}

LegTracker::LegTracker(const LegModelConfig& config, std::span<const std::string> labels) {
  const MarkerNeeds needs = config.model == LegModelKind::Thesis   ? MarkerNeeds::Chain
                            : config.model == LegModelKind::Tracked ? MarkerNeeds::Tracked
                                                                    : MarkerNeeds::Cluster;
  LegMarkerSet set;
  std::string description;
  if (config.explicit_set) {
    set = *config.explicit_set;
    description = "explicit marker set '" + set.name + "'";
  } else if (config.marker_set == "auto") {
    DetectedMarkerSet detected = detect_marker_set(labels, needs);
    set = std::move(detected.set);
    description = std::move(detected.reason);
  } else {
    set = marker_set_preset(config.marker_set);
    description = "marker set '" + set.name + "' (given)";
  }
  switch (config.model) {
    case LegModelKind::Thesis: impl_ = make_thesis_model(config, std::move(set), std::move(description)); break;
    case LegModelKind::Tracked: impl_ = make_tracked_model(config, std::move(set), std::move(description)); break;
    case LegModelKind::Cluster: impl_ = make_cluster_model(config, std::move(set), std::move(description)); break;
  }
  impl_->setup(labels);
}

LegTracker::~LegTracker() = default;
LegTracker::LegTracker(LegTracker&&) noexcept = default;
LegTracker& LegTracker::operator=(LegTracker&&) noexcept = default;

const std::string& LegTracker::marker_set_description() const noexcept {
  return impl_->description_;
}
const LegMarkerSet& LegTracker::marker_set() const noexcept { return impl_->set_; }
const LegModelConfig& LegTracker::config() const noexcept { return impl_->config_; }
bool LegTracker::calibrated() const noexcept { return impl_->calibrated_; }
const std::array<LegLayout, 2>& LegTracker::layouts() const noexcept { return impl_->layouts_; }

CalibrationSummary LegTracker::calibrate(const Trial& trial, const CalibrationWindow& window) {
  const ResolvedMarkerSet r = resolve_marker_set(impl_->set_, trial.labels, impl_->needs());
  const std::vector<std::size_t> required = impl_->calibration_markers(r);
  std::vector<std::size_t> preferred = impl_->preferred_calibration_markers(r);
  WindowFrames frames;
  bool drawn = false;
  if (!preferred.empty()) {
    preferred.insert(preferred.begin(), required.begin(), required.end());
    try {
      frames = select_calibration_frames(trial, preferred, window);
      drawn = true;
    } catch (const std::invalid_argument&) {
      // Too few frames show the preferred points too: the window needs the required ones only.
    }
  }
  if (!drawn) frames = select_calibration_frames(trial, required, window);
  impl_->calibrate(trial, r, frames);
  impl_->calibrated_ = true;
  impl_->reset();
  return {trial.source, frames.end, frames.frames.size(), impl_->prior_samples_, impl_->calibration_note_};
}

void LegTracker::solve(std::span<const Marker> frame, FrameResult& out) noexcept {
  const auto start = std::chrono::steady_clock::now();
  if (!impl_->calibrated_) {
    for (LegResult& leg : out.legs) mark_invalid(leg, 0, 0);
  } else {
    impl_->solve(frame, out);
  }
  out.solve_us = elapsed_us(start);
}

void LegTracker::reset() noexcept { impl_->reset(); }
void LegTracker::save_state() noexcept { impl_->save_state(); }
void LegTracker::restore_state() noexcept { impl_->restore_state(); }

std::vector<std::size_t> LegTracker::calibration_markers(std::span<const std::string> labels) const {
  return impl_->calibration_markers(resolve_marker_set(impl_->set_, labels, impl_->needs()));
}

bool pelvis_frame(const Vec3& left, const Vec3& right, const Vec3& up, Mat3& frame) noexcept {
  Vec3 lateral = right - left;
  lateral -= lateral.dot(up) * up;
  const double n = lateral.norm();
  if (!(n > 1e-6)) return false;  // also false for NaN
  lateral /= n;
  frame.col(0) = lateral;
  frame.col(1) = up.cross(lateral);
  frame.col(2) = up;
  return true;
}

Vec3 regression_hip_centre(const Vec3& left_asis, const Vec3& right_asis, const Vec3& back,
                           const Vec3& up, LegSide side, Mat3& axes) noexcept {
  const Vec3 mid = 0.5 * (left_asis + right_asis);
  const double width = (right_asis - left_asis).norm();
  const Vec3 lateral = (right_asis - left_asis) / width;
  Vec3 forward = all_finite(back) ? Vec3(mid - back) : Vec3(up.cross(lateral));
  forward = (forward - forward.dot(lateral) * lateral).normalized();
  axes.col(0) = lateral;
  axes.col(1) = forward;
  axes.col(2) = lateral.cross(forward);
  const double sign = side == LegSide::Left ? -1.0 : 1.0;
  return mid + width * (sign * 0.36 * lateral - 0.19 * forward - 0.30 * axes.col(2));
}

void setup_hip_ankle_chain(LegSolve& leg, LegSide side, const LegModelConfig& config) {
  leg.solver = make_solver(config.algorithm, tracked_solver_options(config.solver));
  leg.chain.name = std::string(to_string(side));
  leg.chain.joint_count = 3;
  leg.chain.kinds[1] = JointKind::Ball;
}

void gather_markers(std::span<const Marker> frame, const std::vector<std::size_t>& idx, JointArray<Vec3>& out) noexcept {
  for (std::size_t i = 0; i < idx.size() && i < out.size(); ++i) out[i] = marker_at(frame, idx[i]);
}

RigidTemplate cluster_template(const Trial& trial, const std::vector<std::size_t>& idx, const WindowFrames& window) {
  std::vector<JointArray<Vec3>> samples;
  for (std::size_t f : window.frames) {
    JointArray<Vec3> p;
    gather_markers(trial.frame(f), idx, p);
    samples.push_back(p);
  }
  return build_template(samples, idx.size());
}

void seed_from_pole(LegSolve& leg) noexcept {
  ChainTargets& t = leg.targets;
  const Vec3 axis = t.tip - t.root;
  const double d = axis.norm();
  const double l1 = leg.chain.lengths[0];
  const double l2 = leg.chain.lengths[1];
  if (!(d > 1e-9)) {
    t.has_seed = false;
    return;
  }
  const Vec3 u = axis / d;
  Vec3 bend = t.pole - t.pole.dot(u) * u;
  if (!(bend.norm() > 1e-9)) {
    t.has_seed = false;
    return;
  }
  bend.normalize();
  const double a = std::clamp((l1 * l1 - l2 * l2 + d * d) / (2.0 * d), -l1, l1);
  const double r = std::sqrt(std::max(l1 * l1 - a * a, 0.0));
  t.seed[0] = t.root;
  t.seed[1] = t.root + a * u + std::max(r, 0.01) * bend;
  t.seed[2] = t.tip;
  t.has_seed = true;
}

void mark_invalid(LegResult& leg, std::size_t joints, std::size_t points) noexcept {
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  leg.joint_count = joints;
  leg.point_count = points;
  leg.joints.fill(nan);
  leg.estimated.fill(nan);
  leg.status = SolveStatus::InvalidInput;
  leg.iterations = 0;
  leg.residual = std::numeric_limits<double>::quiet_NaN();
  leg.solve_us = 0.0;
}

}  // namespace legik
