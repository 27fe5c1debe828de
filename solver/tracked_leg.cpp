// The tracked model (three-tracker VR setting): pelvis and feet are rigid bodies fitted to their
// marker clusters; hip and ankle centres come from calibrated offsets in those bodies; the knee
// (the point on the knee axis where the knee marker sits) is solved between them, and the knee
// marker is predicted from it through a pose-dependent offset calibrated in the window, then
// compared with the measured knee marker. The bend direction and the offset are affine fits on
// the window plus a kernel correction of what those fits leave there (ResidualKernel).

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "solver/leg_model_impl.hpp"
#include <Eigen/SVD>

#include "solver/knee_bend.hpp"
#include "solver/rigid_fit.hpp"

namespace legik {
namespace {

constexpr double kHipGuessSigma = 0.03;    // metres: weight of the regression hip guess
constexpr double kAnkleGuessSigma = 0.02;  // metres: weight of the ankle-marker guess
//! Angular spread (radians) of the knee marker about the fitted hip centre below which a
//! direction counts as not swept by the window's motion, so that the hip centre follows the
//! regression hip along it (pin_to_excitation). A walking window sweeps 0.18-0.33 rad along the
//! flexion direction and 0.04-0.13 rad sideways, but only 0.012-0.034 rad along the thigh (the
//! sphere's curvature, i.e. the thigh length); a leg that hardly moved sweeps < 0.01 rad. Chosen
//! on the six shared gait trials (docs/accuracy.md, "Tracked model, round 2 (session 10)").
constexpr double kHipExcitation = 0.015;

//! Per-sample ridge penalty of the bend regression's weights (its features are unit-vector
//! components and the flexion measure): small, it only keeps the 11-weight fit well-posed on a
//! short window. Chosen on the shared gait trials (docs/accuracy.md).
constexpr double kBendRidge = 3e-4;
//! Quantile of the window's knee-marker distances from the hip-ankle line taken as its distance
//! at full extension (a low quantile rather than the minimum: robust to one bad frame).
constexpr double kExtendedQuantile = 0.02;
//! Ridge of the knee-marker offset regression (same features as the bend regression): the middle
//! of the 1e-5-1e-4 plateau on the shared gait trials (docs/accuracy.md, "session 3").
constexpr double kOffsetRidge = 3e-5;
//! A leg whose window flexion range is under this fraction of the other leg's is taken as one
//! that stood still in the window (TrackedOptions::mirror_static_leg). On the shared and
//! held-out gait trials the ratio is 0.65-1.53 except c3dorg/sample25/analogfpscale04's left leg
//! (0.08: window hip-ankle range 2 mm against the right leg's 75 mm; docs/accuracy.md).
constexpr double kStaticFlexRatio = 0.25;
//! The residual kernel (TrackedOptions::residual_kernel): the Gaussian's standard deviation in
//! the standardised (pelvis-frame hip-ankle direction, flexion measure) space, and the ridges
//! added to the kernel matrix's unit diagonal. Chosen on the six shared gait trials (plateau:
//! width 0.47-0.79, ridge 0.3-1); the held-out trials were only checked (docs/accuracy.md,
//! "Tracked model (session 10)"). The bend angle's residual (the bulk of the error, the
//! tangential part) takes a smaller ridge than the two offsets' (small and noisy beside the
//! affine offset regression): on the six, angle ridge 0.05-0.5 lower the worst max and the
//! average together, 0.3 taken ("Tracked model (session 11)").
constexpr double kKernelWidth = 0.63;
constexpr double kKernelRidge = 1.0;
constexpr double kKernelAngleRidge = 0.3;
//! The ankle hinge (TrackedOptions::ankle_hinge): the ridge of its plane's offset on the hip's
//! position over the foot (metres), and the share of the hinge's bend angle in the pole.
constexpr double kHingeRidge = 1e-4;
constexpr double kHingeWeight = 0.25;
//! The near-extension blend (TrackedOptions::extension_blend): the share of the window's flexion
//! range (from its straightest leg) over which the knee marker goes from the foot-frame map
//! (FootKneeMap) to the chain's estimate; the weight floor of the map's fit away from extension,
//! its ridge, and the largest move (metres) of the marker toward the map (a bound on the affine
//! map's extrapolation). Chosen on the six shared gait trials (span 0.2 against 0.1-0.5, cap in the
//! middle of the 0.01-0.02 m plateau); the held-out trials were only checked (docs/accuracy.md,
//! "Round 3 (near full extension)").
constexpr double kExtensionSpan = 0.2;
constexpr double kFootMapFloor = 0.05;
constexpr double kFootMapRidge = 1e-4;
constexpr double kFootMapCap = 0.015;

//! The unit component of `v` perpendicular to unit `u`; zero when `v` is along `u`.
Vec3 perpendicular_unit(const Vec3& v, const Vec3& u) noexcept {
  const Vec3 p = v - v.dot(u) * u;
  const double n = p.norm();
  return n > 1e-9 ? Vec3(p / n) : Vec3::Zero();
}

class TrackedModel final : public LegModelImpl {
 public:
  using LegModelImpl::LegModelImpl;
  static constexpr std::size_t kJoints = 4;  //!< hip, knee, ankle (the IK chain) and the toe

  [[nodiscard]] MarkerNeeds needs() const noexcept override { return MarkerNeeds::Tracked; }

  void setup(std::span<const std::string> labels) override {
    stream_ = resolve_marker_set(set_, labels, MarkerNeeds::Tracked);
    for (LegSide side : kLegSides) {
      setup_hip_ankle_chain(legs_[leg_index(side)], side, config_);
      LegLayout& layout = layouts_[leg_index(side)];
      layout = {};
      // hip -> knee -> ankle is the IK chain; the toe (the foot cluster's toe marker, carried by
      // the fitted foot body) ends the leg so that avatar outputs get a Foot and Toes bone.
      layout.joint_names = {"hip", "knee_marker", "ankle", "toe"};
      layout.segment_lengths = {0.0, 0.0, 0.0};
      layout.point_names = {"knee_marker", "knee"};
      layout.point_markers = {set_.legs[leg_index(side)].knee, ""};
    }
  }

  [[nodiscard]] std::vector<std::size_t> calibration_markers(
      const ResolvedMarkerSet& r) const override {
    std::vector<std::size_t> out = r.pelvis;
    for (const ResolvedLeg& leg : r.legs) {
      out.insert(out.end(), leg.foot.begin(), leg.foot.end());
      out.push_back(leg.knee);
    }
    return out;
  }

  void calibrate(const Trial& trial, const ResolvedMarkerSet& r,
                 const WindowFrames& window) override {
    if (r.pelvis.size() != stream_.pelvis.size()) {
      throw std::invalid_argument("tracked model: the calibration trial has " +
                                  std::to_string(r.pelvis.size()) + " pelvis markers, the stream " +
                                  std::to_string(stream_.pelvis.size()));
    }
    pelvis_ = cluster_template(trial, r.pelvis, window);
    std::array<LegSamples, 2> samples;
    for (LegSide side : kLegSides) {
      Leg& leg = legs_[leg_index(side)];
      leg.foot = cluster_template(trial, r.legs[leg_index(side)].foot, window);
      samples[leg_index(side)] = calibrate_leg(trial, r, window, side);
      layouts_[leg_index(side)].segment_lengths = {leg.chain.lengths[0], leg.chain.lengths[1],
                                                   (leg.foot.local[1] - leg.ankle_local).norm()};
    }
    for (LegSide side : kLegSides) {
      const std::size_t i = leg_index(side);
      fit_bend(legs_[i], samples[i], samples[1 - i]);
    }
  }

  void solve(std::span<const Marker> frame, FrameResult& out) noexcept override {
    JointArray<Vec3> pts;
    gather_markers(frame, stream_.pelvis, pts);
    RigidPose pelvis;
    const bool have_pelvis = fit_rigid(pelvis_, pts, pelvis);
    for (LegSide side : kLegSides) {
      Leg& leg = legs_[leg_index(side)];
      LegResult& res = out.legs[leg_index(side)];
      res.measured[0] = marker_at(frame, stream_.legs[leg_index(side)].knee);
      res.measured[1] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
      gather_markers(frame, stream_.legs[leg_index(side)].foot, pts);
      RigidPose foot;
      if (!have_pelvis || !fit_rigid(leg.foot, pts, foot)) {
        mark_invalid(res, kJoints, 2);
        continue;
      }
      ChainTargets& t = leg.targets;
      t.root = pelvis.to_world(leg.hip_local);
      t.tip = ankle_point(leg, foot, pts[2]);
      t.frame = pelvis.rotation * leg.chain_frame_local;
      t.has_pole = true;
      Vec3 correction = Vec3::Zero();
      t.pole = pole_direction(leg, pelvis, foot, correction);
      limit_reach(leg);
      seed_from_pole(leg);
      t.observed[0] = t.root;
      t.observed[2] = t.tip;
      t.weight.fill(0.0);
      t.weight[0] = t.weight[2] = 1.0;
      leg.solver->solve(leg.chain, t, leg.result);
      leg.copy_to(res);
      // The toe: rigid with the foot body, at the layout's ankle-to-toe length.
      res.joint_count = kJoints;
      // The ankle the chain ended at may be pulled toward the hip (limit_reach) or be the ankle
      // marker, so the toe keeps the foot body's ankle-to-toe offset from it.
      res.joints[3] = res.joints[2] + foot.rotation * (leg.foot.local[1] - leg.ankle_local);
      res.point_count = 2;
      res.estimated[0] = knee_marker(leg, pelvis, foot, correction.tail<2>());
      res.estimated[1] = knee_centre(leg, side, res.estimated[0]);
      if (res.status == SolveStatus::InvalidInput) mark_invalid(res, kJoints, 2);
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
    RigidTemplate foot;
    Vec3 hip_local = Vec3::Zero();     //!< pelvis template frame
    Vec3 ankle_local = Vec3::Zero();   //!< foot template frame
    BendLaw bend_foot;
    BendLaw bend_pelvis;
    BendRegression bend_regression;
    //! The knee marker's (along, away from) the hip-ankle line offset from the chain's apex.
    OffsetRegression marker_offset;
    //! The kernel correction of the window's residuals of (bend angle, offset along, away).
    ResidualKernel residual;
    //! The ankle as a hinge in the foot frame (empty unless TrackedOptions::ankle_hinge).
    AnkleHinge hinge;
    Mat3 chain_frame_local = Mat3::Identity();  //!< chain frame in the pelvis template frame
    //! Largest hip-ankle distance solved at: the knee marker (on the lateral epicondyle) stays
    //! off the hip-ankle line by its extended-pose distance instead of the leg going straight.
    double reach = 0.0;
    double flex_min = 0.0;  //!< flexion_measure() range of the calibration window
    double flex_max = 0.0;
    //! The knee marker from the foot frame near extension (empty unless
    //! TrackedOptions::extension_blend).
    FootKneeMap foot_map;
  };

  //! The regression hip centre of one frame (world, regression_hip_centre) and the pelvis axes.
  static Vec3 regression_hip(std::span<const Marker> frame, const ResolvedMarkerSet& r, LegSide side,
                             Mat3& axes) noexcept {
    Vec3 back = Vec3::Zero();
    for (std::size_t i = 2; i < r.pelvis.size(); ++i) back += marker_at(frame, r.pelvis[i]);
    back /= static_cast<double>(r.pelvis.size() - 2);
    // No up fallback: the calibration frames see every pelvis marker.
    const Vec3 no_up = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    return regression_hip_centre(marker_at(frame, r.pelvis[0]), marker_at(frame, r.pelvis[1]), back,
                                 no_up, side, axes);
  }

  //! One leg's calibration samples of the knee marker: its bend direction about the hip-ankle
  //! line and its offset from the chain's apex, per window frame.
  struct LegSamples {
    std::vector<BendSample> bend;
    std::vector<Vec2> offsets;
    //! The knee marker's and the hip centre's offsets from the ankle centre, foot frame.
    std::vector<Vec3> knee_from_ankle;
    std::vector<Vec3> hip_from_ankle;
  };
  //! Lengths, hip and ankle centres, chain frame and reach of one leg; returns its samples.
  LegSamples calibrate_leg(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window,
                           LegSide side);
  //! Fits the bend laws, the bend regression and the marker offset to `own` samples (and, with
  //! TrackedOptions::mirror_static_leg when this leg stood still in the window, to the `other`
  //! leg's, reflected about the pelvis's sagittal plane).
  void fit_bend(Leg& leg, const LegSamples& own, const LegSamples& other) const;
  //! The pole of the laws and the regression, turned about the hip-ankle line by the residual
  //! kernel's angle; `correction` gets the kernel's (angle, along, away) (zero without one).
  Vec3 pole_direction(const Leg& leg, const RigidPose& pelvis, const RigidPose& foot,
                      Vec3& correction) const noexcept;
  //! `pole` (perpendicular to unit u) turned about u toward the ankle hinge's bend direction by
  //! kHingeWeight of their angle; `dist` the hip-ankle distance (capped at the reach), `offset`
  //! the knee marker's (along, away) offset from the chain's apex. `pole` itself without a hinge.
  Vec3 hinge_turn(const Leg& leg, const Mat3& foot, const Vec3& u, double dist, const Vec2& offset,
                  const Vec3& pole) const noexcept;
  //! The pole of the laws and the regression alone (body rotations, unit u, clamped flexion).
  Vec3 pole_from(const Leg& leg, const Mat3& pelvis, const Mat3& foot, const Vec3& u,
                 double flex) const noexcept;
  //! The knee marker: the chain's apex moved by the calibrated offset along the hip-ankle line
  //! and away from it plus the residual kernel's `correction` of both (the chain's joints, and
  //! so its lengths, stay as solved).
  static Vec3 knee_marker(const Leg& leg, const RigidPose& pelvis, const RigidPose& foot,
                          const Vec2& correction) noexcept;
  Vec3 knee_centre(const Leg& leg, LegSide side, const Vec3& marker) const noexcept;
  //! Pulls the ankle target toward the hip onto leg.reach when it is farther (stance frames whose
  //! hip-ankle distance exceeds the extended leg are hip/ankle-centre error, not a straight knee).
  static void limit_reach(Leg& leg) noexcept {
    ChainTargets& t = leg.targets;
    const Vec3 axis = t.tip - t.root;
    const double d = axis.norm();
    if (leg.reach > 0.0 && d > leg.reach) t.tip = t.root + (leg.reach / d) * axis;
  }
  //! The chain's tip: the ankle marker itself (AnkleSource::Marker, when seen) or the fitted
  //! ankle centre carried by the foot body.
  Vec3 ankle_point(const Leg& leg, const RigidPose& foot, const Vec3& ankle_marker) const noexcept {
    if (config_.tracked.ankle == AnkleSource::Marker && all_finite(ankle_marker)) return ankle_marker;
    return foot.to_world(leg.ankle_local);
  }

  ResolvedMarkerSet stream_;
  RigidTemplate pelvis_;
  std::array<Leg, 2> legs_;
};

TrackedModel::LegSamples TrackedModel::calibrate_leg(const Trial& trial, const ResolvedMarkerSet& r,
                                                     const WindowFrames& window, LegSide side) {
  if (r.pelvis.size() < 3 || r.pelvis[0] != find_label(trial.labels, set_.pelvis[0]) ||
      r.pelvis[1] != find_label(trial.labels, set_.pelvis[1])) {
    throw std::invalid_argument("tracked model: the pelvis cluster needs both front markers (" +
                                set_.pelvis[0] + ", " + set_.pelvis[1] + ") and a back marker");
  }
  Leg& leg = legs_[leg_index(side)];
  const ResolvedLeg& idx = r.legs[leg_index(side)];
  std::vector<Vec3> knee_in_pelvis, knee_in_foot, hip_guess, ankle_guess, pelvis_axes_cols[3];
  std::vector<RigidPose> pelvis_poses, foot_poses;
  std::vector<Vec3> knees, ankles;
  for (std::size_t f : window.frames) {
    const std::span<const Marker> frame = trial.frame(f);
    JointArray<Vec3> pts;
    RigidPose pelvis, foot;
    gather_markers(frame, r.pelvis, pts);
    if (!fit_rigid(pelvis_, pts, pelvis)) continue;
    gather_markers(frame, idx.foot, pts);
    if (!fit_rigid(leg.foot, pts, foot)) continue;
    const Vec3 knee = marker_at(frame, idx.knee);
    Mat3 axes;
    hip_guess.push_back(pelvis.to_local(regression_hip(frame, r, side, axes)));
    for (int c = 0; c < 3; ++c) pelvis_axes_cols[c].push_back(pelvis.rotation.transpose() * axes.col(c));
    ankle_guess.push_back(foot.to_local(marker_at(frame, idx.foot[2])));
    knee_in_pelvis.push_back(pelvis.to_local(knee));
    knee_in_foot.push_back(foot.to_local(knee));
    pelvis_poses.push_back(pelvis);
    foot_poses.push_back(foot);
    knees.push_back(knee);
    ankles.push_back(marker_at(frame, idx.foot[2]));
  }
  if (knees.size() < 10) {
    throw std::invalid_argument("tracked model: too few calibration frames with fitted pelvis "
                                "and foot for the " + std::string(to_string(side)) + " leg");
  }
  // The fit's prior is weak against hundreds of window frames, so a direction the knee marker
  // did not sweep (the thigh length in a short walk, everything for a leg that stood) was set by
  // marker noise and soft tissue: along such directions the centre follows the regression hip.
  const Vec3 hip_prior = median(hip_guess);
  const SphereFit hip = pin_to_excitation(
      knee_in_pelvis, fit_sphere(knee_in_pelvis, hip_prior, kHipGuessSigma), hip_prior, kHipExcitation);
  const SphereFit ankle = fit_sphere(knee_in_foot, median(ankle_guess), kAnkleGuessSigma);
  leg.hip_local = hip.centre;
  leg.chain.lengths[0] = hip.radius;
  if (config_.tracked.ankle == AnkleSource::Marker) {
    leg.ankle_local = leg.foot.local[2];
    std::vector<double> shank;
    for (std::size_t i = 0; i < knees.size(); ++i) shank.push_back((knees[i] - ankles[i]).norm());
    leg.chain.lengths[1] = median(shank);
  } else {
    leg.ankle_local = ankle.centre;
    leg.chain.lengths[1] = ankle.radius;
  }
  leg.chain.validate();
  Mat3 axes;
  for (int c = 0; c < 3; ++c) axes.col(c) = median(pelvis_axes_cols[c]);
  // Re-orthonormalise the median axes into a rotation (chain frame in the pelvis template).
  const Eigen::JacobiSVD<Mat3> svd(axes, Eigen::ComputeFullU | Eigen::ComputeFullV);
  leg.chain_frame_local = svd.matrixU() * svd.matrixV().transpose();
  // Bend direction: the knee marker's direction from the hip-ankle line. The marker sits on the
  // knee axis, off the bend plane, so its direction turns as the knee flexes.
  LegSamples out;
  std::vector<BendSample>& samples = out.bend;
  std::vector<double> radial;
  for (std::size_t i = 0; i < knees.size(); ++i) {
    const Vec3 h = pelvis_poses[i].to_world(leg.hip_local);
    const Vec3 a = ankle_point(leg, foot_poses[i], ankles[i]);
    const Vec3 u = (a - h).normalized();
    const Vec3 off = (knees[i] - h) - (knees[i] - h).dot(u) * u;
    radial.push_back(off.norm());
    samples.push_back({pelvis_poses[i].rotation, foot_poses[i].rotation, u, off.normalized(),
                       flexion_measure(leg.chain, (a - h).norm())});
  }
  leg.reach = extended_reach(leg.chain, quantile(radial, kExtendedQuantile));
  // The marker's offset from the apex the chain would have with the window's own hip-ankle
  // distance (capped at the reach, as solve() caps it) and the marker's measured bend direction.
  for (std::size_t i = 0; i < knees.size(); ++i) {
    const Vec3 h = pelvis_poses[i].to_world(leg.hip_local);
    const Vec3 axis = ankle_point(leg, foot_poses[i], ankles[i]) - h;
    const double dist = axis.norm();
    out.offsets.push_back(apex_offset(leg.chain, h, axis / dist, std::min(dist, leg.reach), knees[i]));
    out.knee_from_ankle.push_back(knee_in_foot[i] - leg.ankle_local);
    out.hip_from_ankle.push_back(foot_poses[i].to_local(h) - leg.ankle_local);
  }
  return out;
}

//! The range of the flexion measure over `samples` (none: {0, 0}).
std::pair<double, double> flex_range(std::span<const BendSample> samples) noexcept {
  if (samples.empty()) return {0.0, 0.0};
  const auto [lo, hi] = std::minmax_element(samples.begin(), samples.end(),
                                            [](const BendSample& a, const BendSample& b) { return a.flex < b.flex; });
  return {lo->flex, hi->flex};
}

void TrackedModel::fit_bend(Leg& leg, const LegSamples& own, const LegSamples& other) const {
  const auto [own_lo, own_hi] = flex_range(own.bend);
  const auto [other_lo, other_hi] = flex_range(other.bend);
  LegSamples all = own;
  if (config_.tracked.mirror_static_leg && own_hi - own_lo < kStaticFlexRatio * (other_hi - other_lo)) {
    // This leg hardly moved in the window (it stood while the other walked): its laws would be
    // fitted to one pose and extrapolated to every other. The other leg walks the pattern this
    // one will walk (as in the pose prior): its samples reflected about the pelvis's sagittal
    // plane are added. Every template frame is the world frame of the window's first frame, so
    // one reflection S (about the pelvis's lateral axis) serves the pelvis and both feet: a
    // direction v -> P S P^T v, a foot rotation F -> P S P^T F S.
    const Vec3 lateral = leg.chain_frame_local.col(0);
    const Mat3 s = Mat3::Identity() - 2.0 * lateral * lateral.transpose();
    for (std::size_t i = 0; i < other.bend.size(); ++i) {
      const BendSample& o = other.bend[i];
      const Mat3 sw = o.pelvis * s * o.pelvis.transpose();
      all.bend.push_back({o.pelvis, sw * o.foot * s, sw * o.axis, sw * o.direction, o.flex});
      all.offsets.push_back(other.offsets[i]);
    }
  }
  std::tie(leg.flex_min, leg.flex_max) = flex_range(all.bend);
  // The hinge is the leg's own foot geometry: fitted to its own samples only.
  leg.hinge = config_.tracked.ankle_hinge
                  ? fit_ankle_hinge(own.knee_from_ankle, own.hip_from_ankle, kHingeRidge)
                  : AnkleHinge{};
  // Like the hinge, the foot's own geometry: its own samples only.
  leg.foot_map = FootKneeMap{};
  if (config_.tracked.extension_blend) {
    std::vector<double> flex;
    flex.reserve(own.bend.size());
    for (const BendSample& s : own.bend) flex.push_back(s.flex);
    leg.foot_map = fit_foot_knee_map(own.knee_from_ankle, own.hip_from_ankle, flex, kExtensionSpan,
                                     kFootMapFloor, kFootMapRidge);
  }
  leg.bend_foot = fit_bend_law(all.bend, true);
  leg.bend_pelvis = fit_bend_law(all.bend, false);
  leg.bend_regression = fit_bend_regression(all.bend, kBendRidge);
  leg.marker_offset = fit_offset_regression(all.bend, all.offsets, kOffsetRidge);
  leg.residual = {};
  if (!config_.tracked.residual_kernel) return;
  // What the affine fits leave on the window: the measured bend direction's angle about u from
  // the pole they give, and the offsets less the offset regression's (clamped) estimate.
  std::vector<Vec3> residuals;
  residuals.reserve(all.bend.size());
  for (std::size_t i = 0; i < all.bend.size(); ++i) {
    const BendSample& s = all.bend[i];
    Vec3 pole = perpendicular_unit(pole_from(leg, s.pelvis, s.foot, s.axis, s.flex), s.axis);
    const Vec2 fitted = leg.marker_offset.predict(s.pelvis, s.foot, s.axis, s.flex);
    // The sample's hip-ankle distance from its (unclamped) flexion measure, capped as solve() is.
    const double l = leg.chain.lengths[0] + leg.chain.lengths[1];
    pole = hinge_turn(leg, s.foot, s.axis, std::min(l - s.flex * s.flex, leg.reach), fitted, pole);
    const double angle = std::atan2(s.axis.dot(pole.cross(s.direction)), pole.dot(s.direction));
    const Vec2 off = all.offsets[i] - fitted;
    residuals.emplace_back(angle, off.x(), off.y());
  }
  leg.residual = fit_residual_kernel(all.bend, residuals, kKernelWidth,
                                     Vec3(kKernelAngleRidge, kKernelRidge, kKernelRidge));
}

Vec3 TrackedModel::knee_marker(const Leg& leg, const RigidPose& pelvis, const RigidPose& foot,
                               const Vec2& correction) noexcept {
  const Vec3& h = leg.result.joints[0];
  const Vec3& k = leg.result.joints[1];
  const Vec3 axis = leg.result.joints[2] - h;
  const double dist = axis.norm();
  if (!(dist > 1e-9)) return k;
  const Vec3 u = axis / dist;
  const double flex = std::clamp(flexion_measure(leg.chain, dist), leg.flex_min, leg.flex_max);
  const Vec2 off = leg.marker_offset.predict(pelvis.rotation, foot.rotation, u, flex) + correction;
  const Vec3 marker = k + off.x() * u + off.y() * perpendicular_unit(k - h, u);
  if (leg.foot_map.empty()) return marker;
  // Near full extension, toward the foot-frame estimate (no bend angle in it): by the flexion
  // measure of the distance solved at, over the window's range; the move toward it capped.
  const double reached = leg.reach > 0.0 ? std::min(dist, leg.reach) : dist;
  const double w = extension_weight(flexion_measure(leg.chain, reached), leg.flex_min,
                                    leg.flex_max, kExtensionSpan);
  if (w >= 1.0) return marker;
  const Vec3 q = foot.to_local(leg.targets.root) - leg.ankle_local;
  Vec3 toward = foot.to_world(leg.ankle_local + leg.foot_map.predict(q)) - marker;
  const double n = toward.norm();
  if (n > kFootMapCap) toward *= kFootMapCap / n;
  return marker + (1.0 - w) * toward;
}

Vec3 TrackedModel::pole_direction(const Leg& leg, const RigidPose& pelvis, const RigidPose& foot,
                                  Vec3& correction) const noexcept {
  const Vec3 axis = leg.targets.tip - leg.targets.root;
  const double dist = axis.norm();
  const Vec3 u = axis / dist;
  // The laws and the regression are fitted over the window's flexion range only: outside it (a
  // stance leg straighter than any calibration frame, a deeper bend) their quadratic / affine
  // terms extrapolate and the bend direction can swing by 90-180 degrees (docs/accuracy.md).
  const double flex = std::clamp(flexion_measure(leg.chain, dist), leg.flex_min, leg.flex_max);
  Vec3 pole = pole_from(leg, pelvis.rotation, foot.rotation, u, flex);
  correction = leg.residual.predict(pelvis.rotation, u, flex);
  if (!leg.hinge.empty()) {
    // The hinge's turn comes before the kernel's, which was fitted to what the two leave.
    const double reached = leg.reach > 0.0 ? std::min(dist, leg.reach) : dist;
    const Vec2 offset = leg.marker_offset.predict(pelvis.rotation, foot.rotation, u, flex);
    pole = hinge_turn(leg, foot.rotation, u, reached, offset, perpendicular_unit(pole, u));
  }
  if (correction.x() == 0.0) return pole;
  const Vec3 perp = pole - pole.dot(u) * u;
  return std::cos(correction.x()) * perp + std::sin(correction.x()) * u.cross(perp);
}

Vec3 TrackedModel::hinge_turn(const Leg& leg, const Mat3& foot, const Vec3& u, double dist,
                              const Vec2& offset, const Vec3& pole) const noexcept {
  if (leg.hinge.empty() || !(dist > 1e-9)) return pole;
  // The apex's offset from the hip itself: -(along, radial).
  const Vec2 apex = apex_offset(leg.chain, Vec3::Zero(), u, dist, Vec3::Zero());
  const double phi = kHingeWeight * leg.hinge.bend_angle(foot, u, dist, offset.x() - apex.x(),
                                                         offset.y() - apex.y(), pole);
  return std::cos(phi) * pole + std::sin(phi) * u.cross(pole);
}

Vec3 TrackedModel::pole_from(const Leg& leg, const Mat3& pelvis, const Mat3& foot, const Vec3& u,
                             double flex) const noexcept {
  const Vec3 f = leg.bend_foot.predict(foot, u, flex);
  const Vec3 p = leg.bend_pelvis.predict(pelvis, u, flex);
  switch (config_.tracked.pole) {
    case PoleSource::Foot: return f;
    case PoleSource::Pelvis: return p;
    case PoleSource::Both: return f + p;
    case PoleSource::Regression: return leg.bend_regression.predict(pelvis, foot, u, flex);
    case PoleSource::All: {
      // The regression's estimate of a unit vector is shorter where the window's directions
      // disagree (e.g. near full extension, where the marker passes close to the hip-ankle line
      // and its direction turns fast): its length weighs it against the unit angle laws.
      const Vec3 r = leg.bend_regression.predict(pelvis, foot, u, flex);
      return (r - r.dot(u) * u) + perpendicular_unit(f + p, u);
    }
  }
  return f;
}

Vec3 TrackedModel::knee_centre(const Leg& leg, LegSide side, const Vec3& marker) const noexcept {
  const Vec3& h = leg.result.joints[0];
  const Vec3& k = marker;
  if (config_.tracked.knee_marker_offset == 0.0) return k;
  // The knee axis is taken as the pelvis's lateral axis made perpendicular to the thigh; medial
  // is toward the subject's right for the left leg (+lateral) and toward the left for the right.
  const Vec3 thigh = (h - k).normalized();
  Vec3 axis = leg.targets.frame.col(0);
  axis -= axis.dot(thigh) * thigh;
  const double n = axis.norm();
  if (!(n > 1e-9)) return k;
  const double sign = side == LegSide::Left ? 1.0 : -1.0;
  return k + (sign * config_.tracked.knee_marker_offset / n) * axis;
}

}  // namespace

std::unique_ptr<LegModelImpl> make_tracked_model(const LegModelConfig& config, LegMarkerSet set,
                                                 std::string description) {
  return std::make_unique<TrackedModel>(config, std::move(set), std::move(description));
}

}  // namespace legik
