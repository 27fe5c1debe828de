// The segment-cluster model (CAST-style clusters of three or more markers on the pelvis, thigh,
// shank and foot; no anatomical knee marker). Every segment is a rigid body fitted to its cluster
// (Kabsch, rigid_fit.hpp). The joint centres are calibrated in the window from the segments'
// relative motion (functional_joints.hpp): the hip by SCoRE (pelvis <-> thigh; the Bell regression
// when the window moves the hip too little), the knee on the SARA axis (thigh <-> shank), the ankle
// by SCoRE (shank <-> foot, SARA when the window moves it like a hinge). Per frame the hip carried
// by the pelvis, the knee carried by thigh and shank and the ankle carried by shank and foot feed
// the same hip -> knee -> ankle chain solve as the tracked model, with the calibrated lengths; the
// toe rides on the foot body.
//
// What is compared (there is no knee marker): the solved joints against the centres each
// adjacent segment predicts: hip vs the thigh's hip, knee vs the thigh's and the shank's knee,
// ankle vs the shank's and the foot's ankle. Their disagreement is the model's own consistency
// (skin motion of the clusters, calibration error), not an error against a landmark.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "solver/functional_joints.hpp"
#include "solver/leg_model_impl.hpp"
#include "solver/rigid_fit.hpp"

namespace legik {
namespace {

//! Smallest knee excitation for a SARA axis (the second smallest direction: flexion must
//! dominate); the shared walking trials have 0.13-0.38.
constexpr double kMinHingeExcitation = 0.10;

std::string fixed(double v, int digits = 3) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", digits, v);
  return buf.data();
}

class ClusterModel final : public LegModelImpl {
 public:
  using LegModelImpl::LegModelImpl;
  static constexpr std::size_t kJoints = 4;  //!< hip, knee, ankle (the IK chain) and the toe
  static constexpr std::size_t kPoints = 5;

  [[nodiscard]] MarkerNeeds needs() const noexcept override { return MarkerNeeds::Cluster; }

  void setup(std::span<const std::string> labels) override {
    stream_ = resolve_marker_set(set_, labels, MarkerNeeds::Cluster);
    for (LegSide side : kLegSides) {
      setup_hip_ankle_chain(legs_[leg_index(side)], side, config_);
      LegLayout& layout = layouts_[leg_index(side)];
      layout = {};
      layout.joint_names = {"hip", "knee", "ankle", "toe"};
      layout.segment_lengths = {0.0, 0.0, 0.0};
      // Solved joint vs the centre one adjacent segment's cluster carries (no marker behind any).
      layout.point_names = {"hip", "knee", "knee_shank", "ankle", "ankle_foot"};
      layout.point_markers.assign(kPoints, "");
    }
  }

  [[nodiscard]] std::vector<std::size_t> calibration_markers(const ResolvedMarkerSet& r) const override {
    std::vector<std::size_t> out = r.pelvis;
    for (const ResolvedLeg& leg : r.legs) {
      for (const auto* c : {&leg.thigh, &leg.shank, &leg.foot_cluster}) out.insert(out.end(), c->begin(), c->end());
    }
    return out;
  }

  void calibrate(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window) override {
    check_same_clusters(r);
    pelvis_ = cluster_template(trial, r.pelvis, window);
    calibration_note_.clear();
    for (LegSide side : kLegSides) calibrate_leg(trial, r, window, side);
  }

  void solve(std::span<const Marker> frame, FrameResult& out) noexcept override {
    RigidPose pelvis;
    const bool have_pelvis = fit(frame, stream_.pelvis, pelvis_, pelvis);
    for (LegSide side : kLegSides) {
      Leg& leg = legs_[leg_index(side)];
      const ResolvedLeg& idx = stream_.legs[leg_index(side)];
      LegResult& res = out.legs[leg_index(side)];
      RigidPose thigh, shank, foot;
      if (!have_pelvis || !fit(frame, idx.thigh, leg.thigh, thigh) || !fit(frame, idx.shank, leg.shank, shank) ||
          !fit(frame, idx.foot_cluster, leg.foot, foot)) {
        mark_invalid(res, kJoints, kPoints);
        continue;
      }
      const Vec3 hip_thigh = thigh.to_world(leg.hip_in_thigh);
      const Vec3 knee_thigh = thigh.to_world(leg.knee_in_thigh);
      const Vec3 knee_shank = shank.to_world(leg.knee_in_shank);
      const Vec3 ankle_shank = shank.to_world(leg.ankle_in_shank);
      const Vec3 ankle_foot = foot.to_world(leg.ankle_in_foot);
      ChainTargets& t = leg.targets;
      t.root = pelvis.to_world(leg.hip_in_pelvis);
      // The tip: the ankle reached from the hip through the clusters' knee with the calibrated
      // lengths (toward the mean of the thigh's and shank's knee, then toward the mean of the
      // shank's and foot's ankle). Near full extension the hip-ankle distance alone fixes the knee
      // badly (a 1 cm longer hip-ankle line moves a 0.97-extended knee by ~3 cm toward it), so the
      // clusters' knee, not that distance, decides the bend.
      const Vec3 knee = 0.5 * (knee_thigh + knee_shank);
      const Vec3 ankle = 0.5 * (ankle_shank + ankle_foot);
      const Vec3 knee_at = t.root + leg.chain.lengths[0] * (knee - t.root).normalized();
      t.tip = knee_at + leg.chain.lengths[1] * (ankle - knee_at).normalized();
      t.has_pole = true;
      t.pole = knee - t.root;
      seed_from_pole(leg);
      t.observed[0] = t.root;
      t.observed[2] = t.tip;
      t.weight.fill(0.0);
      t.weight[0] = t.weight[2] = 1.0;
      leg.solver->solve(leg.chain, t, leg.result);
      leg.copy_to(res);
      res.joint_count = kJoints;
      res.joints[3] = res.joints[2] + foot.rotation * (leg.foot.local[0] - leg.ankle_in_foot);
      res.point_count = kPoints;
      const std::array<Vec3, kPoints> predicted{hip_thigh, knee_thigh, knee_shank, ankle_shank, ankle_foot};
      const std::array<std::size_t, kPoints> joint{0, 1, 1, 2, 2};
      for (std::size_t p = 0; p < kPoints; ++p) {
        res.estimated[p] = res.joints[joint[p]];
        res.measured[p] = predicted[p];
      }
      if (res.status == SolveStatus::InvalidInput) mark_invalid(res, kJoints, kPoints);
    }
  }

  void reset() noexcept override {
    for (Leg& leg : legs_) {
      if (leg.solver) leg.solver->reset();
    }
  }
  void save_state() noexcept override {
    for (Leg& leg : legs_) leg.save_state();
  }
  void restore_state() noexcept override {
    for (Leg& leg : legs_) leg.restore_state();
  }

 private:
  struct Leg : LegSolve {
    RigidTemplate thigh, shank, foot;
    Vec3 hip_in_pelvis = Vec3::Zero();
    Vec3 hip_in_thigh = Vec3::Zero();
    Vec3 knee_in_thigh = Vec3::Zero();
    Vec3 knee_in_shank = Vec3::Zero();
    Vec3 ankle_in_shank = Vec3::Zero();
    Vec3 ankle_in_foot = Vec3::Zero();
  };

  static bool fit(std::span<const Marker> frame, const std::vector<std::size_t>& idx, const RigidTemplate& tmpl,
                  RigidPose& pose) noexcept {
    JointArray<Vec3> pts;
    gather_markers(frame, idx, pts);
    return fit_rigid(tmpl, pts, pose);
  }

  //! The templates are indexed like the stream's clusters: a calibration trial must resolve the
  //! same number of markers per cluster.
  void check_same_clusters(const ResolvedMarkerSet& r) const {
    auto same = [](const std::vector<std::size_t>& a, const std::vector<std::size_t>& b) { return a.size() == b.size(); };
    bool ok = same(r.pelvis, stream_.pelvis);
    for (std::size_t i = 0; i < 2; ++i) {
      ok = ok && same(r.legs[i].thigh, stream_.legs[i].thigh) && same(r.legs[i].shank, stream_.legs[i].shank) &&
           same(r.legs[i].foot_cluster, stream_.legs[i].foot_cluster);
    }
    if (!ok) throw std::invalid_argument("cluster model: the calibration trial's clusters have other markers than the stream's");
  }

  void calibrate_leg(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window, LegSide side);
  //! The regression hip (Bell et al. 1990) in the pelvis frame, median over the window; false when
  //! the pelvis cluster does not start with both ASIS and a back marker.
  bool regression_hip(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window,
                      const std::vector<RigidPose>& pelvis, const std::vector<std::size_t>& used, LegSide side,
                      Vec3& hip) const;

  ResolvedMarkerSet stream_;
  RigidTemplate pelvis_;
  std::array<Leg, 2> legs_;
};

bool ClusterModel::regression_hip(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window,
                                  const std::vector<RigidPose>& pelvis, const std::vector<std::size_t>& used,
                                  LegSide side, Vec3& hip) const {
  if (r.pelvis.size() < 3 || set_.pelvis.size() < 3 || r.pelvis[0] != find_label(trial.labels, set_.pelvis[0]) ||
      r.pelvis[1] != find_label(trial.labels, set_.pelvis[1])) {
    return false;
  }
  std::vector<Vec3> local;
  for (std::size_t k = 0; k < used.size(); ++k) {
    const std::span<const Marker> frame = trial.frame(window.frames[used[k]]);
    Vec3 back = Vec3::Zero();
    for (std::size_t i = 2; i < r.pelvis.size(); ++i) back += marker_at(frame, r.pelvis[i]);
    back /= static_cast<double>(r.pelvis.size() - 2);
    const Vec3 no_up = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    Mat3 axes;
    const Vec3 h = regression_hip_centre(marker_at(frame, r.pelvis[0]), marker_at(frame, r.pelvis[1]), back, no_up,
                                         side, axes);
    if (all_finite(h)) local.push_back(pelvis[k].to_local(h));
  }
  if (local.empty()) return false;
  hip = median(local);
  return true;
}

void ClusterModel::calibrate_leg(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window,
                                 LegSide side) {
  Leg& leg = legs_[leg_index(side)];
  const ResolvedLeg& idx = r.legs[leg_index(side)];
  leg.thigh = cluster_template(trial, idx.thigh, window);
  leg.shank = cluster_template(trial, idx.shank, window);
  leg.foot = cluster_template(trial, idx.foot_cluster, window);
  std::vector<RigidPose> pelvis, thigh, shank, foot;
  std::vector<std::size_t> used;  // index into window.frames
  for (std::size_t k = 0; k < window.frames.size(); ++k) {
    const std::span<const Marker> frame = trial.frame(window.frames[k]);
    RigidPose p, t, s, f;
    if (!fit(frame, r.pelvis, pelvis_, p) || !fit(frame, idx.thigh, leg.thigh, t) ||
        !fit(frame, idx.shank, leg.shank, s) || !fit(frame, idx.foot_cluster, leg.foot, f)) {
      continue;
    }
    pelvis.push_back(p);
    thigh.push_back(t);
    shank.push_back(s);
    foot.push_back(f);
    used.push_back(k);
  }
  const std::string who = std::string(to_string(side)) + " ";
  if (used.size() < 10) {
    throw std::invalid_argument("cluster model: too few calibration frames with all four segments fitted for the " +
                                who + "leg");
  }
  std::string note = who + "hip: ";
  // Hip: SCoRE pelvis <-> thigh; with too little motion the regression from the ASIS.
  const FunctionalJoint hip = fit_score(pelvis, thigh);
  Vec3 regressed = Vec3::Zero();
  if (hip.excitation_ball >= config_.cluster.hip_min_excitation) {
    leg.hip_in_pelvis = hip.in_a;
    leg.hip_in_thigh = hip.in_b;
    note += "SCoRE (excitation " + fixed(hip.excitation_ball) + ", rms " + fixed(hip.rms_residual * 1000.0, 1) + " mm)";
  } else if (regression_hip(trial, r, window, pelvis, used, side, regressed)) {
    leg.hip_in_pelvis = regressed;
    std::vector<Vec3> in_thigh;
    for (std::size_t k = 0; k < used.size(); ++k) in_thigh.push_back(thigh[k].to_local(pelvis[k].to_world(regressed)));
    leg.hip_in_thigh = median(in_thigh);
    note += "regression (Bell et al. 1990): the window's hip motion is too small for SCoRE (excitation " +
            fixed(hip.excitation_ball) + " < " + fixed(config_.cluster.hip_min_excitation) + ")";
  } else {
    leg.hip_in_pelvis = hip.in_a;
    leg.hip_in_thigh = hip.in_b;
    note += "SCoRE, ill-conditioned (excitation " + fixed(hip.excitation_ball) +
            ") and no ASIS pair for the regression";
  }
  // Ankle: SCoRE shank <-> foot; a hinge-like window gives SARA's least-norm point on the axis.
  const FunctionalJoint ankle_ball = fit_score(shank, foot);
  const bool ankle_is_ball = ankle_ball.excitation_ball >= config_.cluster.ankle_min_excitation;
  const FunctionalJoint ankle = ankle_is_ball ? ankle_ball : fit_sara(shank, foot);
  leg.ankle_in_shank = ankle.in_a;
  leg.ankle_in_foot = ankle.in_b;
  note += "; ankle: " + std::string(ankle_is_ball ? "SCoRE" : "SARA axis") + " (excitation " +
          fixed(ankle_ball.excitation_ball) + ")";
  // Knee: the SARA axis thigh <-> shank, and on it the point nearest the hip-ankle line over the
  // window (the mechanical axis of the leg passes through the knee centre): the point of the axis
  // the hip -> knee -> ankle chain bends at, between the condyles whatever side the clusters sit.
  const FunctionalJoint knee = fit_sara(thigh, shank);
  if (knee.excitation_hinge < kMinHingeExcitation) {
    throw std::invalid_argument("cluster model: the " + who + "knee flexes too little in the calibration window for a "
                                "functional axis (SARA excitation " + fixed(knee.excitation_hinge) + " < " +
                                fixed(kMinHingeExcitation) + "); calibrate on a window with walking or knee bends");
  }
  // The shank's half of the axis points the same way in the world as the thigh's: move both by s.
  const double sign = (thigh[0].rotation * knee.axis_a).dot(shank[0].rotation * knee.axis_b) >= 0.0 ? 1.0 : -1.0;
  auto place_knee = [&] {
    double num = 0.0, den = 0.0;
    for (std::size_t k = 0; k < used.size(); ++k) {
      const Vec3 h = pelvis[k].to_world(leg.hip_in_pelvis);
      const Vec3 u = (shank[k].to_world(leg.ankle_in_shank) - h).normalized();
      const Vec3 e0 = thigh[k].to_world(knee.in_a) - h;
      const Vec3 e1 = thigh[k].rotation * knee.axis_a;
      const Vec3 p0 = e0 - e0.dot(u) * u;
      const Vec3 p1 = e1 - e1.dot(u) * u;
      num += p0.dot(p1);
      den += p1.dot(p1);
    }
    const double s = den > 1e-12 ? -num / den : 0.0;
    leg.knee_in_thigh = knee.in_a + s * knee.axis_a;
    leg.knee_in_shank = knee.in_b + sign * s * knee.axis_b;
  };
  place_knee();
  if (!ankle_is_ball) {
    // A hinge ankle is placed along its axis where the axis crosses the plane through the knee
    // centre perpendicular to the knee axis (the leg's plane: hip, knee and ankle centres lie in
    // it for a hinge knee), instead of at the least-norm point, which sits toward the clusters'
    // side. Both are fixed in the shank frame; the knee is placed again with the new ankle.
    const Vec3 n = knee.axis_b;
    const Vec3& d = ankle.axis_a;
    if (std::abs(n.dot(d)) > 0.5) {
      leg.ankle_in_shank = ankle.in_a + (n.dot(leg.knee_in_shank - ankle.in_a) / n.dot(d)) * d;
      std::vector<Vec3> in_foot;
      for (std::size_t k = 0; k < used.size(); ++k) in_foot.push_back(foot[k].to_local(shank[k].to_world(leg.ankle_in_shank)));
      leg.ankle_in_foot = median(in_foot);
      place_knee();
      note += ", on the knee's plane";
    }
  }
  note += "; knee: SARA axis (excitation " + fixed(knee.excitation_hinge) + "), point nearest the hip-ankle line";
  leg.chain.lengths[0] = (leg.hip_in_thigh - leg.knee_in_thigh).norm();
  leg.chain.lengths[1] = (leg.knee_in_shank - leg.ankle_in_shank).norm();
  leg.chain.validate();
  layouts_[leg_index(side)].segment_lengths = {leg.chain.lengths[0], leg.chain.lengths[1],
                                               (leg.foot.local[0] - leg.ankle_in_foot).norm()};
  calibration_note_ += (calibration_note_.empty() ? "" : "; ") + note;
}

}  // namespace

std::unique_ptr<LegModelImpl> make_cluster_model(const LegModelConfig& config, LegMarkerSet set,
                                                 std::string description) {
  return std::make_unique<ClusterModel>(config, std::move(set), std::move(description));
}

}  // namespace legik
