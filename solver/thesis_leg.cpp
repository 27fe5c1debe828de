// The thesis model: per leg a chain through markers (origin -> knee -> heel -> toe tip); only the
// origin and the toe tip are inputs, the other joints are solved and compared with their markers.
// A heel-less set (LegMarkerSet::hip_regression: hip -> knee -> ankle -> toe) starts the chain at
// the hip joint centre regressed from the ASIS and back markers of each frame instead.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Geometry>

#include "solver/leg_model_impl.hpp"
#include "solver/rigid_fit.hpp"

namespace legik {
namespace {

class ThesisModel final : public LegModelImpl {
 public:
  using LegModelImpl::LegModelImpl;

  [[nodiscard]] MarkerNeeds needs() const noexcept override { return MarkerNeeds::Chain; }

  void setup(std::span<const std::string> labels) override {
    stream_ = resolve_marker_set(set_, labels, MarkerNeeds::Chain);
    stream_back_ = back_markers(stream_);
    const std::size_t n = stream_.legs[0].chain.size();
    if (stream_.legs[1].chain.size() != n || n < 3 || n > kMaxChainJoints) {
      throw std::invalid_argument("thesis model: both chains need the same length (3..8), have " +
                                  std::to_string(n) + " and " +
                                  std::to_string(stream_.legs[1].chain.size()));
    }
    for (LegSide side : kLegSides) {
      Leg& leg = legs_[leg_index(side)];
      leg.solver = make_solver(config_.algorithm, config_.solver);
      leg.chain.name = std::string(to_string(side));
      leg.chain.joint_count = n;
      if (config_.variant == ThesisVariant::Constrained) apply_limits(side, leg.chain);
      fill_layout(side);
    }
  }

  [[nodiscard]] std::vector<std::size_t> calibration_markers(
      const ResolvedMarkerSet& r) const override {
    std::vector<std::size_t> out;
    for (const ResolvedLeg& leg : r.legs) out.insert(out.end(), leg.chain.begin(), leg.chain.end());
    // The heel-less sets' regressed hip centre: the back markers calibrate it too (their mean
    // gives the tilt). The prior's hip root does without them where they are missing (calibrate).
    if (set_.hip_regression) {
      for (std::size_t i : back_markers(r)) out.push_back(i);
    }
    return out;
  }

  //! The prior's hip root: a window whose frames also show the back markers, where there is one.
  [[nodiscard]] std::vector<std::size_t> preferred_calibration_markers(const ResolvedMarkerSet& r) const override {
    if (set_.hip_regression || config_.variant != ThesisVariant::Prior || !prior_options().hip_root) return {};
    return back_markers(r);
  }

  void calibrate(const Trial& trial, const ResolvedMarkerSet& r,
                 const WindowFrames& window) override {
    calibrate_up(trial, r, window);
    calibration_back_ = back_markers(r);
    prior_hip_root_ = config_.variant == ThesisVariant::Prior && prior_options().hip_root;
    calibration_note_.clear();
    if (prior_hip_root_) {
      calibration_note_ = back_seen(trial, window, calibration_back_)
                              ? "chain root: the regressed hip centre (ASIS and back markers)"
                              : "chain root: the regressed hip centre, the pelvis's tilt from the up axis "
                                "(no sacrum or PSIS marker in the calibration window)";
    }
    rate_ = trial.rate > 0.0 ? trial.rate : 100.0;
    const std::size_t n = legs_[0].chain.joint_count;
    std::array<Samples, 2> samples;
    for (LegSide side : kLegSides) {
      Leg& leg = legs_[leg_index(side)];
      Samples& sm = samples[leg_index(side)];
      collect(trial, r, window, side, sm);
      if (sm.rest.size() < 3 || sm.poses.empty()) {
        throw std::invalid_argument("thesis model: too few usable calibration frames for the " +
                                    std::string(to_string(side)) + " leg");
      }
      for (std::size_t j = 0; j + 1 < n; ++j) leg.chain.lengths[j] = median(sm.lengths[j]);
      leg.chain.validate();
      for (std::size_t j = 0; j < n; ++j) {
        std::vector<Vec3> pts;
        for (const auto& pose : sm.rest) pts.push_back(pose[j]);
        leg.rest[j] = median(pts);
      }
      layouts_[leg_index(side)].segment_lengths.assign(leg.chain.lengths.begin(),
                                                   leg.chain.lengths.begin() +
                                                       static_cast<std::ptrdiff_t>(n - 1));
    }
    frame_lengths_ = false;
    if (config_.variant != ThesisVariant::Prior) return;
    frame_lengths_ = prior_options().frame_lengths;
    for (LegSide side : kLegSides) {
      const Samples& own = samples[leg_index(side)];
      std::vector<PosePrior::Key> keys = own.keys;
      std::vector<JointArray<Vec3>> poses = own.poses;
      std::vector<JointArray<double>> lengths;
      if (frame_lengths_) lengths = own.pose_lengths;
      if (prior_options().mirror_other_leg) {
        // The other leg walks the same pattern half a cycle later: mirrored about the pelvis's
        // sagittal plane it doubles the poses the window shows.
        const Samples& other = samples[1 - leg_index(side)];
        std::vector<PosePrior::Key> mirrored_keys = other.keys;
        std::vector<JointArray<Vec3>> mirrored_poses = other.poses;
        for (std::size_t i = 0; i < other.keys.size(); ++i) {
          PosePrior::Key& k = mirrored_keys[i];
          k(0) = -k(0);
          k(3) = -k(3);  // the toe's height (k(6), k(7)) is its own leg's, mirror-invariant
          for (std::size_t j = 0; j < n; ++j) mirrored_poses[i][j].x() = -mirrored_poses[i][j].x();
        }
        // The legs are not mirror images: the mirrored poses move by (part of) their mean error
        // as predictors of this leg's own window poses (PosePriorOptions::mirror_offset).
        if (prior_options().mirror_offset != 0.0) {
          const JointArray<Vec3> offset =
              PosePrior::mirror_offset(own.keys, own.poses, mirrored_keys, mirrored_poses, n, prior_options());
          for (std::size_t i = 0; i < other.keys.size(); ++i) {
            for (std::size_t j = 1; j < n; ++j) mirrored_poses[i][j] += offset[j];
            mirrored_keys[i].head<3>() += offset[n - 1];  // the key's toe is the pose's toe
          }
        }
        keys.insert(keys.end(), mirrored_keys.begin(), mirrored_keys.end());
        poses.insert(poses.end(), mirrored_poses.begin(), mirrored_poses.end());
        if (frame_lengths_) {
          // The other leg's lengths differ from this one's: its change from its own calibrated
          // length carries over.
          const Chain& own_chain = legs_[leg_index(side)].chain;
          const Chain& theirs = legs_[1 - leg_index(side)].chain;
          for (JointArray<double> l : other.pose_lengths) {
            for (std::size_t j = 0; j + 1 < n; ++j) l[j] += own_chain.lengths[j] - theirs.lengths[j];
            lengths.push_back(l);
          }
        }
      }
      legs_[leg_index(side)].prior.build(keys, poses, n, prior_options(), lengths);
      prior_samples_ = legs_[leg_index(side)].prior.sample_count();
    }
  }

  void solve(std::span<const Marker> frame, FrameResult& out) noexcept override {
    const std::size_t n = legs_[0].chain.joint_count;
    const Vec3 left = marker_at(frame, stream_.legs[0].chain[0]);
    const Vec3 right = marker_at(frame, stream_.legs[1].chain[0]);
    Mat3 pelvis;
    const bool have_frame = pelvis_frame(left, right, up_, pelvis);
    for (LegSide side : kLegSides) {
      Leg& leg = legs_[leg_index(side)];
      LegResult& res = out.legs[leg_index(side)];
      const std::vector<std::size_t>& idx = stream_.legs[leg_index(side)].chain;
      for (std::size_t j = 1; j + 1 < n; ++j) res.measured[j - 1] = marker_at(frame, idx[j]);
      const Vec3 root = config_.variant == ThesisVariant::Sacrum ? Vec3(0.5 * (left + right))
                        : hip_root() ? hip_centre(frame, left, right, stream_back_, side)
                                              : marker_at(frame, idx[0]);
      const Vec3 tip = marker_at(frame, idx[n - 1]);
      if (!have_frame || !all_finite(root) || !all_finite(tip)) {
        mark_invalid(res, n, n - 2);
        leg.has_prev = false;
        continue;
      }
      ChainTargets& t = leg.targets;
      t.root = root;
      t.tip = tip;
      t.frame = pelvis;
      t.has_seed = true;
      const Vec3 other_tip = marker_at(frame, stream_.legs[1 - leg_index(side)].chain[n - 1]);
      seed_pose(leg, pelvis, root, tip, other_tip);
      t.observed[0] = root;
      t.observed[n - 1] = tip;
      t.weight.fill(0.0);
      t.weight[0] = 1.0;
      t.weight[n - 1] = 1.0;
      leg.solver->solve(leg.chain, t, leg.result);
      leg.copy_to(res);
      res.length_count = frame_lengths_ ? n - 1 : 0;
      if (frame_lengths_) res.lengths = leg.chain.lengths;
      res.point_count = n - 2;
      for (std::size_t j = 1; j + 1 < n; ++j) res.estimated[j - 1] = leg.result.joints[j];
      if (res.status == SolveStatus::InvalidInput) mark_invalid(res, n, n - 2);
    }
  }

  void reset() noexcept override {
    for (Leg& leg : legs_) {
      leg.has_prev = false;
      if (leg.solver) leg.solver->reset();
    }
  }
  void save_state() noexcept override {
    for (Leg& leg : legs_) {
      leg.save_state();
      leg.saved_has_prev = leg.has_prev;
      leg.saved_prev_toe = leg.prev_toe;
      leg.saved_prev_height = leg.prev_height;
    }
  }
  void restore_state() noexcept override {
    for (Leg& leg : legs_) {
      leg.restore_state();
      leg.has_prev = leg.saved_has_prev;
      leg.prev_toe = leg.saved_prev_toe;
      leg.prev_height = leg.saved_prev_height;
    }
  }

 private:
  struct Leg : LegSolve {
    JointArray<Vec3> rest{};  //!< calibration pose relative to the root, pelvis frame
    PosePrior prior;
    JointArray<Vec3> prior_pose{};
    bool has_prev = false;
    Vec3 prev_toe = Vec3::Zero();
    bool saved_has_prev = false;
    Vec3 saved_prev_toe = Vec3::Zero();
    double prev_height = 0.0;  //!< the previous frame's toe height above the floor
    double saved_prev_height = 0.0;
  };

  //! Calibration samples of one leg: poses relative to the root in the pelvis frame.
  struct Samples {
    std::vector<JointArray<Vec3>> rest;   //!< every usable window frame
    std::vector<PosePrior::Key> keys;     //!< frames whose predecessor is usable (velocity)
    std::vector<JointArray<Vec3>> poses;  //!< pose of each key
    std::vector<JointArray<double>> pose_lengths;  //!< segment lengths of each key's frame
    std::array<std::vector<double>, kMaxChainJoints> lengths;
  };

  void collect(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window,
               LegSide side, Samples& out) const {
    const std::size_t n = legs_[0].chain.joint_count;
    bool have_prev = false;
    std::size_t prev_frame = 0;
    Vec3 prev_toe = Vec3::Zero();
    double prev_height = 0.0;
    for (std::size_t f : window.frames) {
      JointArray<Vec3> p;
      Mat3 frame;
      if (!chain_points(trial.frame(f), r, side, p, frame)) continue;
      JointArray<Vec3> local{};
      for (std::size_t j = 0; j < n; ++j) local[j] = frame.transpose() * (p[j] - p[0]);
      JointArray<double> lengths{};
      for (std::size_t j = 0; j + 1 < n; ++j) {
        lengths[j] = (p[j + 1] - p[j]).norm();
        out.lengths[j].push_back(lengths[j]);
      }
      const Vec3 toe = local[n - 1];
      const double height =  // make_key clamps it at 0
          toe_height(p[n - 1], marker_at(trial.frame(f), r.legs[1 - leg_index(side)].chain.back()));
      if (have_prev && prev_frame + 1 == f) {
        out.keys.push_back(PosePrior::make_key(toe, (toe - prev_toe) * rate_, prior_options(), height,
                                               (height - prev_height) * rate_));
        out.poses.push_back(local);
        out.pose_lengths.push_back(lengths);
      }
      have_prev = true;
      prev_frame = f;
      prev_toe = toe;
      prev_height = height;
      out.rest.push_back(local);
    }
  }

  void apply_limits(LegSide side, Chain& chain) const {
    const std::size_t n = chain.joint_count;
    std::vector<JointLimit> limits = config_.limits[leg_index(side)];
    if (limits.empty()) limits = thesis_table2_limits(n);
    if (limits.size() != n) {
      throw std::invalid_argument("constrained variant: the " + std::string(to_string(side)) +
                                  " chain has " + std::to_string(n) + " joints but " +
                                  std::to_string(limits.size()) + " limits were given");
    }
    for (std::size_t j = 0; j < n; ++j) {
      chain.limits[j] = limits[j];
      chain.kinds[j] = JointKind::Ball;
    }
    const auto& roles = set_.legs[leg_index(side)].roles;
    for (std::size_t j = 0; j < n && j < roles.size(); ++j) {
      if (roles[j] == "knee") chain.kinds[j] = JointKind::Hinge;
    }
  }

  void fill_layout(LegSide side) {
    const LegMarkerNames& names = set_.legs[leg_index(side)];
    LegLayout& layout = layouts_[leg_index(side)];
    const std::size_t n = names.chain.size();
    layout = {};
    for (std::size_t j = 0; j < n; ++j) {
      std::string role = j < names.roles.size() ? names.roles[j] : "joint" + std::to_string(j);
      if (j == 0 && config_.variant == ThesisVariant::Sacrum) role = "sacrum";
      layout.joint_names.push_back(role);
      if (j > 0 && j + 1 < n) {
        layout.point_names.push_back(role);
        layout.point_markers.push_back(names.chain[j]);
      }
    }
    layout.segment_lengths.assign(n - 1, 0.0);
  }

  //! The chain's points (root replaced by the sacrum in that variant) and the pelvis frame.
  bool chain_points(std::span<const Marker> frame, const ResolvedMarkerSet& r, LegSide side,
                    JointArray<Vec3>& p, Mat3& pelvis) const {
    const Vec3 left = marker_at(frame, r.legs[0].chain[0]);
    const Vec3 right = marker_at(frame, r.legs[1].chain[0]);
    if (!pelvis_frame(left, right, up_, pelvis)) return false;
    const auto& idx = r.legs[leg_index(side)].chain;
    for (std::size_t j = 0; j < idx.size(); ++j) p[j] = marker_at(frame, idx[j]);
    if (hip_root()) p[0] = hip_centre(frame, left, right, calibration_back_, side);
    if (config_.variant == ThesisVariant::Sacrum) p[0] = 0.5 * (left + right);
    return all_finite(p[0]);
  }

  //! The prior's options: LegModelConfig::heel_less_prior on the heel-less chain, else prior.
  [[nodiscard]] const PosePriorOptions& prior_options() const noexcept {
    return set_.hip_regression ? config_.heel_less_prior : config_.prior;
  }

  //! The chain starts at the regressed hip centre: heel-less sets always, the prior variant by
  //! default (PosePriorOptions::hip_root); the plain variants keep the ASIS marker (or sacrum).
  [[nodiscard]] bool hip_root() const noexcept { return set_.hip_regression || prior_hip_root_; }

  //! True when a back marker (sacrum or PSIS) is seen in at least 90 % of the window's frames
  //! (the regression then takes the pelvis's tilt from them, else from the up axis).
  static bool back_seen(const Trial& trial, const WindowFrames& window, const std::vector<std::size_t>& back) {
    if (back.empty() || window.frames.empty()) return false;
    std::size_t seen = 0;
    for (std::size_t f : window.frames) {
      for (std::size_t i : back) {
        if (all_finite(marker_at(trial.frame(f), i))) {
          ++seen;
          break;
        }
      }
    }
    return 10 * seen >= 9 * window.frames.size();
  }

  //! The pelvis markers that are not a chain origin (sacrum, PSIS): the back of the pelvis.
  static std::vector<std::size_t> back_markers(const ResolvedMarkerSet& r) {
    std::vector<std::size_t> out;
    for (std::size_t i : r.pelvis) {
      if (i != r.legs[0].chain.front() && i != r.legs[1].chain.front()) out.push_back(i);
    }
    return out;
  }

  //! The regressed hip centre of one side (hip_regression sets): the back markers seen in this
  //! frame give the pelvis's forward axis, the calibrated up axis when none is seen.
  Vec3 hip_centre(std::span<const Marker> frame, const Vec3& left_asis, const Vec3& right_asis,
                  const std::vector<std::size_t>& back, LegSide side) const noexcept {
    Vec3 sum = Vec3::Zero();
    int seen = 0;
    for (std::size_t i : back) {
      const Vec3 b = marker_at(frame, i);
      if (all_finite(b)) sum += b, ++seen;
    }
    const Vec3 mean = seen > 0 ? Vec3(sum / seen) : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    Mat3 axes;
    return regression_hip_centre(left_asis, right_asis, mean, up_, side, axes);
  }

  //! World up: the mean direction from the toe tips to the chain origins in the window.
  void calibrate_up(const Trial& trial, const ResolvedMarkerSet& r, const WindowFrames& window) {
    Vec3 sum = Vec3::Zero();
    for (std::size_t f : window.frames) {
      for (const ResolvedLeg& leg : r.legs) {
        const Vec3 d = marker_at(trial.frame(f), leg.chain.front()) -
                       marker_at(trial.frame(f), leg.chain.back());
        if (all_finite(d)) sum += d;
      }
    }
    if (!(sum.norm() > 0.0)) throw std::invalid_argument("thesis model: cannot find the up axis");
    up_ = sum.normalized();
  }

  //! The toe's height above the floor (PosePriorOptions::toe_height_weight): above the other
  //! toe along the up axis (negative values are clamped by the key), 0 when that is missing.
  [[nodiscard]] double toe_height(const Vec3& tip, const Vec3& other_tip) const noexcept {
    return all_finite(other_tip) ? up_.dot(tip - other_tip) : 0.0;
  }

  void seed_pose(Leg& leg, const Mat3& pelvis, const Vec3& root, const Vec3& tip, const Vec3& other_tip) noexcept {
    const std::size_t n = leg.chain.joint_count;
    const JointArray<Vec3>* local = &leg.rest;
    if (config_.variant == ThesisVariant::Prior) {
      const Vec3 toe = pelvis.transpose() * (tip - root);
      const Vec3 vel = leg.has_prev ? Vec3((toe - leg.prev_toe) * rate_) : Vec3(Vec3::Zero());
      const double height = toe_height(tip, other_tip);  // make_key clamps it at 0
      const double height_rate = leg.has_prev ? (height - leg.prev_height) * rate_ : 0.0;
      // With per-frame lengths (the prior was built with them) the chain's lengths become this
      // frame's, which the seed and the solve then keep; without, lookup leaves them alone.
      leg.prior.lookup(leg.prior.make_key(toe, vel, height, height_rate), leg.prior_pose, leg.chain.lengths);
      local = &leg.prior_pose;
      leg.prev_toe = toe;
      leg.prev_height = height;
      leg.has_prev = true;
    }
    for (std::size_t j = 0; j < n; ++j) leg.targets.seed[j] = root + pelvis * (*local)[j];
    leg.targets.seed[0] = root;
    if (config_.variant == ThesisVariant::Prior && prior_options().exact_length_seed) {
      // The mean of several poses has shorter segments: keep its directions, the chain's lengths.
      for (std::size_t j = 1; j < n; ++j) {
        const Vec3 d = pelvis * ((*local)[j] - (*local)[j - 1]);
        const double len = d.norm();
        if (len > 1e-9) leg.targets.seed[j] = leg.targets.seed[j - 1] + (leg.chain.lengths[j - 1] / len) * d;
      }
    }
    // Half the turn: the largest of the fractions 1/4, 1/2, 3/4, 1 that lowered every knee and
    // heel mean of the six shared trials (FABRIK; a full turn raised two heel means).
    if (config_.variant == ThesisVariant::Prior) align_toward_tip(leg.targets.seed, n, root, tip);
    // The analytic solver bends toward the pole: the seeded knee (the joint before the heel).
    leg.targets.has_pole = n >= 3;
    leg.targets.pole = leg.targets.seed[n >= 4 ? n - 3 : 1] - root;
  }

  //! Turns the prior's pose about the chain origin by half the rotation that points its toe at
  //! this frame's toe (the rotation that points it at the bisector of the two directions): the
  //! looked-up pose's toe is near this frame's, not on it, and the solver alone closes that gap by
  //! bending the chain (docs/accuracy.md, "Accuracy round 2 (session 8)").
  static void align_toward_tip(JointArray<Vec3>& seed, std::size_t n, const Vec3& root,
                               const Vec3& tip) noexcept {
    const Vec3 from = seed[n - 1] - root;
    const Vec3 to = tip - root;
    if (!(from.norm() > 1e-9) || !(to.norm() > 1e-9)) return;
    const Vec3 half = from.normalized() + to.normalized();
    if (!(half.norm() > 1e-9)) return;  // opposite directions: no unique turn
    const Mat3 turn = Eigen::Quaterniond::FromTwoVectors(from, half).toRotationMatrix();
    for (std::size_t j = 1; j < n; ++j) seed[j] = root + turn * (seed[j] - root);
  }

  ResolvedMarkerSet stream_;
  std::vector<std::size_t> stream_back_;       //!< back markers of the stream (hip_regression)
  std::vector<std::size_t> calibration_back_;  //!< and of the calibration trial
  //! The prior variant roots its chain at the regressed hip centre (PosePriorOptions::hip_root);
  //! set by calibrate.
  bool prior_hip_root_ = false;
  //! The prior variant sets the chain's lengths per frame (PosePriorOptions::frame_lengths); set
  //! by calibrate.
  bool frame_lengths_ = false;
  std::array<Leg, 2> legs_;
  Vec3 up_ = Vec3::UnitZ();
  double rate_ = 100.0;
};

}  // namespace

std::unique_ptr<LegModelImpl> make_thesis_model(const LegModelConfig& config, LegMarkerSet set,
                                                std::string description) {
  return std::make_unique<ThesisModel>(config, std::move(set), std::move(description));
}

}  // namespace legik
