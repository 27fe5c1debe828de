#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "solver/types.hpp"

namespace legik {

//! How the prior maps a key to a pose.
enum class PriorMethod {
  Knn,     ///< inverse-distance weighted mean of the k nearest calibration samples, moved by
           ///< part of the affine map's slope toward the query (PosePriorOptions::knn_slope)
  Linear,  ///< affine least-squares regression key -> pose
};
[[nodiscard]] PriorMethod parse_prior_method(std::string_view name);  //!< "knn" | "linear"
[[nodiscard]] std::string_view to_string(PriorMethod m) noexcept;

struct PosePriorOptions {
  PriorMethod method = PriorMethod::Knn;
  std::size_t neighbours = 8;       //!< k (1..16)
  //! Seconds: key = [toe position, velocity × this]. 0.15 since session 13 (0.1 before; with the
  //! mirror offset below, docs/accuracy.md "Thesis prior (session 13)").
  double velocity_weight_s = 0.15;
  std::size_t max_samples = 600;    //!< calibration samples kept (evenly thinned); bounds lookup cost
  bool mirror_other_leg = true;     //!< add the other leg's samples mirrored about the sagittal plane
  //! Thesis prior variant: the mirrored samples are moved by this fraction of their mean error
  //! as a predictor of this leg's own window poses (PosePrior::mirror_offset). The legs are not
  //! mirror images of each other (marker placement, a pelvis frame turned against the walking
  //! direction): unmoved, the mirrored poses pulled each leg's heel toward the mirror image of
  //! the other leg's (mean lateral heel errors of opposite sign on the two legs, up to 2.6 cm).
  //! 0: the mirrored samples as they are, session 12's prior (docs/accuracy.md, "Thesis prior
  //! (session 13)").
  double mirror_offset = 0.5;
  //! Thesis prior variant: root the chain at the regressed hip joint centre (ASIS + back markers,
  //! regression_hip_centre) instead of the ASIS marker: the femur is rigid, so the hip centre's
  //! distance to the knee marker varies far less with hip flexion than the ASIS marker's.
  bool hip_root = true;
  //! k-NN: the neighbours' weighted mean pose belongs to their weighted mean key, not to the
  //! query; this fraction of the affine map's slope times (query - that mean key) is added to
  //! it (0: the plain mean; 1 would put the prior's toe on the measured one, which a toe turn
  //! of the whole way showed to be worse). Session 11: 0.2 (docs/accuracy.md).
  double knn_slope = 0.2;
  //! Thesis prior variant: the seed is built from the prior pose's segment directions with the
  //! calibrated lengths (the mean of several poses has shorter segments), before the toe turn.
  bool exact_length_seed = true;
  //! Thesis prior variant: the chain's segment lengths are set per frame to the neighbours'
  //! weighted mean of the window samples' own lengths (with the same slope term, clamped to the
  //! window's range of each length) instead of the calibrated ones: the chain's points are
  //! markers, not joints, so their distances change with the pose (knee marker -> heel marker with
  //! the ankle's flexion). The solver keeps the frame's lengths exactly (docs/accuracy.md,
  //! "Thesis prior (session 12)").
  bool frame_lengths = true;
  //! Thesis prior variant: key units per metre of the toe's height above the floor, the key's
  //! seventh component. The pelvis-frame toe cannot tell stance (toe on the floor, hip high)
  //! from swing (hip lower); the world can. The floor is the other toe: the height is this toe's
  //! above the other one along the calibrated up axis, clamped at 0 (0 for the lower toe; a
  //! fixed floor level from the window failed on a trial on stairs, docs/accuracy.md "Thesis
  //! prior (session 13)", round 2). Used by the neighbour search only: the k-NN slope term leaves
  //! the height components out. 0: the prior of session 13's first round, to the digit.
  double toe_height_weight = 1.5;
  //! Seconds: the key's eighth component is the height's rate of change (m/s) times this and
  //! toe_height_weight.
  double toe_height_velocity_s = 0.05;
};

//! The heel-less chain's prior options (LegModelConfig::heel_less_prior): session 13's mirror
//! offset and velocity weight were chosen on chains with a heel marker; the heel-less chain
//! (hip -> knee -> ankle -> toe) keeps session 12's prior, no mirror offset and 0.1 s, and no
//! toe height in the key.
[[nodiscard]] inline PosePriorOptions heel_less_prior_defaults() noexcept {
  PosePriorOptions o;
  o.mirror_offset = 0.0;
  o.velocity_weight_s = 0.1;
  o.toe_height_weight = 0.0;
  return o;
}

//! The subject-specific pose prior: the chain's pose in the pelvis frame, keyed by the toe's
//! position and velocity relative to the chain origin in the pelvis frame (metres, m/s) and
//! its height above the floor and that height's rate of change (PosePriorOptions::toe_height_weight).
//! Built once from the calibration window; lookup() is noexcept and allocation-free.
class PosePrior {
 public:
  //! The key's components: the toe's position and velocity (kMotionSize), then its height above
  //! the floor and that height's rate of change.
  static constexpr int kMotionSize = 6;
  static constexpr int kKeySize = kMotionSize + 2;
  using Key = Eigen::Matrix<double, kKeySize, 1>;
  static constexpr std::size_t kMaxNeighbours = 16;

  //! keys[i] -> poses[i] (pose = joint positions relative to the origin, pelvis frame, first
  //! `joint_count` entries used) and, when `lengths` is not empty, -> lengths[i] (the sample's
  //! segment lengths, joint j -> j+1, metres; first joint_count - 1 used). Throws
  //! std::invalid_argument on empty or mismatched input.
  void build(const std::vector<Key>& keys, const std::vector<JointArray<Vec3>>& poses,
             std::size_t joint_count, const PosePriorOptions& options,
             const std::vector<JointArray<double>>& lengths = {});
  //! PosePriorOptions::mirror_offset: options.mirror_offset times the mean, over the own samples,
  //! of (own pose - the pose a prior built from the mirrored samples alone gives for its key),
  //! per joint (pelvis frame, relative to the origin; the first joint_count entries, the origin's
  //! zero). Zero when the option is 0 or either set is empty. Throws like build() on mismatched
  //! input. Calibration-time only (allocates).
  [[nodiscard]] static JointArray<Vec3> mirror_offset(const std::vector<Key>& own_keys,
                                                      const std::vector<JointArray<Vec3>>& own_poses,
                                                      const std::vector<Key>& mirrored_keys,
                                                      const std::vector<JointArray<Vec3>>& mirrored_poses,
                                                      std::size_t joint_count, const PosePriorOptions& options);
  [[nodiscard]] bool empty() const noexcept { return keys_.empty() && !linear_ready_; }
  [[nodiscard]] std::size_t sample_count() const noexcept { return keys_.size(); }
  //! True when built with the samples' segment lengths (lookup can predict them).
  [[nodiscard]] bool has_lengths() const noexcept { return has_lengths_; }
  //! The key of a toe at `toe` (relative to origin, pelvis frame) moving at `velocity`.
  //! `height` (m) is the toe's height above the floor (clamped at 0), `height_rate` (m/s) its
  //! rate of change (PosePriorOptions::toe_height_weight).
  [[nodiscard]] Key make_key(const Vec3& toe, const Vec3& velocity, double height = 0.0,
                             double height_rate = 0.0) const noexcept {
    return make_key(toe, velocity, options_, height, height_rate);
  }
  [[nodiscard]] static Key make_key(const Vec3& toe, const Vec3& velocity, const PosePriorOptions& o,
                                    double height = 0.0, double height_rate = 0.0) noexcept {
    Key k;
    k << toe, velocity * o.velocity_weight_s, o.toe_height_weight * std::max(0.0, height),
        o.toe_height_weight * o.toe_height_velocity_s * height_rate;
    return k;
  }
  //! Writes the predicted pose (relative to the origin, pelvis frame) into `pose`.
  void lookup(const Key& key, JointArray<Vec3>& pose) const noexcept;
  //! The same, and the predicted segment lengths (interpolated like the pose, clamped to the
  //! samples' range of each length) into the first joint_count - 1 entries of `lengths`; these
  //! are left as they are when built without lengths.
  void lookup(const Key& key, JointArray<Vec3>& pose, JointArray<double>& lengths) const noexcept;

 private:
  void lookup_knn(const Key& key, JointArray<Vec3>& pose, JointArray<double>* lengths) const noexcept;
  void lookup_linear(const Key& key, JointArray<Vec3>& pose, JointArray<double>* lengths) const noexcept;
  //! Clamps each predicted length to the samples' range.
  void clamp_lengths(JointArray<double>& lengths) const noexcept;

  PosePriorOptions options_;
  std::size_t joint_count_ = 0;
  std::vector<Key> keys_;
  std::vector<JointArray<Vec3>> poses_;
  std::vector<JointArray<double>> lengths_;
  bool has_lengths_ = false;
  JointArray<double> length_min_{};
  JointArray<double> length_max_{};
  bool linear_ready_ = false;
  //! Affine map: pose coordinate j = coef_[j] · [key, 1]; segment length j =
  //! coef_[kLengthCoef + j] · [key, 1]. The k-NN slope term uses its first kMotionSize key columns.
  static constexpr std::size_t kLengthCoef = 3 * kMaxChainJoints;
  std::array<Eigen::Matrix<double, kKeySize + 1, 1>, kLengthCoef + kMaxChainJoints> coef_{};
};

}  // namespace legik
