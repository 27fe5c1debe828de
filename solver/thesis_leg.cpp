// The thesis model: per leg a chain through markers (origin -> knee -> heel -> toe tip); only the
// origin and the toe tip are inputs, the other joints are solved and compared with their markers.

#include <cmath>
#include <stdexcept>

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
    const std::size_t n = stream_.legs[0].chain.size();
    if (stream_.legs[1].chain.size() != n || n < 3 || n > kMaxChainJoints) {
      throw std::invalid_argument("thesis model: both chains need the same length (3..8), have " +
                                  std::to_string(n) + " and " +
                                  std::to_string(stream_.legs[1].chain.size()));
    }
    for (Side side : kSides) {
      Leg& leg = legs_[index(side)];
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
    return out;
  }

  void calibrate(const Trial& trial, const ResolvedMarkerSet& r,
                 const WindowFrames& window) override {
    calibrate_up(trial, r, window);
    rate_ = trial.rate > 0.0 ? trial.rate : 100.0;
    const std::size_t n = legs_[0].chain.joint_count;
    for (Side side : kSides) {
      Leg& leg = legs_[index(side)];
      leg.rest_samples.clear();
      std::vector<JointArray<Vec3>> poses;  // chain joints relative to the root, pelvis frame
      std::vector<PosePrior::Key> keys;
      std::vector<double> lengths[kMaxChainJoints];
      bool have_prev = false;
      std::size_t prev_frame = 0;
      Vec3 prev_toe = Vec3::Zero();
      for (std::size_t f : window.frames) {
        JointArray<Vec3> p;
        Mat3 frame;
        if (!chain_points(trial.frame(f), r, side, p, frame)) continue;
        JointArray<Vec3> local{};
        for (std::size_t j = 0; j < n; ++j) local[j] = frame.transpose() * (p[j] - p[0]);
        for (std::size_t j = 0; j + 1 < n; ++j) lengths[j].push_back((p[j + 1] - p[j]).norm());
        const Vec3 toe = local[n - 1];
        if (have_prev && prev_frame + 1 == f) {
          keys.push_back(
              PosePrior::make_key(toe, (toe - prev_toe) * rate_, config_.prior.velocity_weight_s));
          poses.push_back(local);
        }
        have_prev = true;
        prev_frame = f;
        prev_toe = toe;
        leg.rest_samples.push_back(local);
      }
      if (leg.rest_samples.size() < 3 || poses.empty()) {
        throw std::invalid_argument("thesis model: too few usable calibration frames for the " +
                                    std::string(to_string(side)) + " leg");
      }
      for (std::size_t j = 0; j + 1 < n; ++j) leg.chain.lengths[j] = median(lengths[j]);
      leg.chain.validate();
      for (std::size_t j = 0; j < n; ++j) {
        std::vector<Vec3> pts;
        for (const auto& s : leg.rest_samples) pts.push_back(s[j]);
        leg.rest[j] = median(pts);
      }
      leg.rest_samples.clear();
      if (config_.variant == ThesisVariant::Prior) {
        PosePriorOptions opts = config_.prior;
        leg.prior.build(keys, poses, n, opts);
        prior_samples_ = leg.prior.sample_count();
      }
      layouts_[index(side)].segment_lengths.assign(leg.chain.lengths.begin(),
                                                   leg.chain.lengths.begin() +
                                                       static_cast<std::ptrdiff_t>(n - 1));
    }
  }

  void solve(std::span<const Marker> frame, FrameResult& out) noexcept override {
    const std::size_t n = legs_[0].chain.joint_count;
    const Vec3 left = marker_at(frame, stream_.legs[0].chain[0]);
    const Vec3 right = marker_at(frame, stream_.legs[1].chain[0]);
    Mat3 pelvis;
    const bool have_frame = pelvis_frame(left, right, up_, pelvis);
    for (Side side : kSides) {
      Leg& leg = legs_[index(side)];
      LegResult& res = out.legs[index(side)];
      const std::vector<std::size_t>& idx = stream_.legs[index(side)].chain;
      for (std::size_t j = 1; j + 1 < n; ++j) res.measured[j - 1] = marker_at(frame, idx[j]);
      const Vec3 root = config_.variant == ThesisVariant::Sacrum ? Vec3(0.5 * (left + right))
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
      seed_pose(leg, pelvis, root, tip);
      t.observed[0] = root;
      t.observed[n - 1] = tip;
      t.weight.fill(0.0);
      t.weight[0] = 1.0;
      t.weight[n - 1] = 1.0;
      leg.solver->solve(leg.chain, t, leg.result);
      leg.copy_to(res);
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

 private:
  struct Leg : LegSolve {
    JointArray<Vec3> rest{};  //!< calibration pose relative to the root, pelvis frame
    std::vector<JointArray<Vec3>> rest_samples;
    PosePrior prior;
    JointArray<Vec3> prior_pose{};
    bool has_prev = false;
    Vec3 prev_toe = Vec3::Zero();
  };

  void apply_limits(Side side, Chain& chain) const {
    const std::size_t n = chain.joint_count;
    std::vector<JointLimit> limits = config_.limits[index(side)];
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
    const auto& roles = set_.legs[index(side)].roles;
    for (std::size_t j = 0; j < n && j < roles.size(); ++j) {
      if (roles[j] == "knee") chain.kinds[j] = JointKind::Hinge;
    }
  }

  void fill_layout(Side side) {
    const LegMarkerNames& names = set_.legs[index(side)];
    LegLayout& layout = layouts_[index(side)];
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
  bool chain_points(std::span<const Marker> frame, const ResolvedMarkerSet& r, Side side,
                    JointArray<Vec3>& p, Mat3& pelvis) const {
    const Vec3 left = marker_at(frame, r.legs[0].chain[0]);
    const Vec3 right = marker_at(frame, r.legs[1].chain[0]);
    if (!pelvis_frame(left, right, up_, pelvis)) return false;
    const auto& idx = r.legs[index(side)].chain;
    for (std::size_t j = 0; j < idx.size(); ++j) p[j] = marker_at(frame, idx[j]);
    if (config_.variant == ThesisVariant::Sacrum) p[0] = 0.5 * (left + right);
    return true;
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

  void seed_pose(Leg& leg, const Mat3& pelvis, const Vec3& root, const Vec3& tip) noexcept {
    const std::size_t n = leg.chain.joint_count;
    const JointArray<Vec3>* local = &leg.rest;
    if (config_.variant == ThesisVariant::Prior) {
      const Vec3 toe = pelvis.transpose() * (tip - root);
      const Vec3 vel = leg.has_prev ? Vec3((toe - leg.prev_toe) * rate_) : Vec3(Vec3::Zero());
      leg.prior.lookup(leg.prior.make_key(toe, vel), leg.prior_pose);
      local = &leg.prior_pose;
      leg.prev_toe = toe;
      leg.has_prev = true;
    }
    for (std::size_t j = 0; j < n; ++j) leg.targets.seed[j] = root + pelvis * (*local)[j];
    leg.targets.seed[0] = root;
  }

  ResolvedMarkerSet stream_;
  std::array<Leg, 2> legs_;
  Vec3 up_ = Vec3::UnitZ();
  double rate_ = 100.0;
};

}  // namespace

std::unique_ptr<LegModelImpl> make_thesis_model(const LegModelConfig& config, MarkerSet set,
                                                std::string description) {
  return std::make_unique<ThesisModel>(config, std::move(set), std::move(description));
}

}  // namespace legik
