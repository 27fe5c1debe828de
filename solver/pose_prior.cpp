#include "solver/pose_prior.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace legik {

PriorMethod parse_prior_method(std::string_view name) {
  if (name == "knn") return PriorMethod::Knn;
  if (name == "linear") return PriorMethod::Linear;
  throw std::invalid_argument("unknown pose-prior method '" + std::string(name) +
                              "' (known: knn, linear)");
}

std::string_view to_string(PriorMethod m) noexcept {
  return m == PriorMethod::Knn ? "knn" : "linear";
}

void PosePrior::build(const std::vector<Key>& keys, const std::vector<JointArray<Vec3>>& poses,
                      std::size_t joint_count, const PosePriorOptions& options,
                      const std::vector<JointArray<double>>& lengths) {
  if (keys.empty() || keys.size() != poses.size() ||
      (!lengths.empty() && lengths.size() != keys.size())) {
    throw std::invalid_argument("pose prior: needs matching, non-empty keys and poses (got " +
                                std::to_string(keys.size()) + " keys, " +
                                std::to_string(poses.size()) + " poses, " +
                                std::to_string(lengths.size()) + " length sets)");
  }
  if (options.neighbours < 1 || options.neighbours > kMaxNeighbours) {
    throw std::invalid_argument("pose prior: neighbours must be 1.." +
                                std::to_string(kMaxNeighbours));
  }
  options_ = options;
  joint_count_ = joint_count;
  keys_.clear();
  poses_.clear();
  lengths_.clear();
  has_lengths_ = !lengths.empty();
  linear_ready_ = false;
  const std::size_t segments = joint_count > 0 ? joint_count - 1 : 0;
  const std::size_t keep = std::max<std::size_t>(1, std::min(options.max_samples, keys.size()));
  for (std::size_t i = 0; i < keep; ++i) {
    const std::size_t src = i * keys.size() / keep;
    keys_.push_back(keys[src]);
    poses_.push_back(poses[src]);
    if (has_lengths_) lengths_.push_back(lengths[src]);
  }
  if (has_lengths_) {
    for (std::size_t j = 0; j < segments; ++j) {
      length_min_[j] = lengths.front()[j];
      length_max_[j] = lengths.front()[j];
      for (const JointArray<double>& l : lengths) {
        length_min_[j] = std::min(length_min_[j], l[j]);
        length_max_[j] = std::max(length_max_[j], l[j]);
      }
    }
  }
  const bool knn_slope = options.method == PriorMethod::Knn && options.knn_slope != 0.0;
  if (options.method != PriorMethod::Linear && !knn_slope) return;
  // Ridge-regularised normal equations over all samples (not only the thinned ones).
  Eigen::Matrix<double, kKeySize + 1, kKeySize + 1> ata = Eigen::Matrix<double, kKeySize + 1, kKeySize + 1>::Zero();
  std::array<Eigen::Matrix<double, kKeySize + 1, 1>, kLengthCoef + kMaxChainJoints> atb{};
  for (auto& b : atb) b.setZero();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    Eigen::Matrix<double, kKeySize + 1, 1> a;
    a << keys[i], 1.0;
    ata += a * a.transpose();
    for (std::size_t j = 0; j < joint_count; ++j) {
      for (int k = 0; k < 3; ++k) atb[3 * j + static_cast<std::size_t>(k)] += a * poses[i][j](k);
    }
    if (has_lengths_) {
      for (std::size_t j = 0; j < segments; ++j) atb[kLengthCoef + j] += a * lengths[i][j];
    }
  }
  ata.diagonal().head<kKeySize>().array() += 1e-6 * static_cast<double>(keys.size());
  const auto solver = ata.ldlt();
  for (std::size_t j = 0; j < 3 * joint_count; ++j) coef_[j] = solver.solve(atb[j]);
  if (has_lengths_) {
    for (std::size_t j = 0; j < segments; ++j) coef_[kLengthCoef + j] = solver.solve(atb[kLengthCoef + j]);
  }
  linear_ready_ = true;
}

JointArray<Vec3> PosePrior::mirror_offset(const std::vector<Key>& own_keys,
                                          const std::vector<JointArray<Vec3>>& own_poses,
                                          const std::vector<Key>& mirrored_keys,
                                          const std::vector<JointArray<Vec3>>& mirrored_poses,
                                          std::size_t joint_count, const PosePriorOptions& options) {
  JointArray<Vec3> offset{};
  for (Vec3& o : offset) o.setZero();
  if (own_keys.size() != own_poses.size()) {
    throw std::invalid_argument("pose prior: mirror offset needs as many own poses as keys (got " +
                                std::to_string(own_keys.size()) + " keys, " +
                                std::to_string(own_poses.size()) + " poses)");
  }
  if (options.mirror_offset == 0.0 || own_keys.empty() || mirrored_keys.empty()) return offset;
  PosePrior mirrored;
  mirrored.build(mirrored_keys, mirrored_poses, joint_count, options);
  JointArray<Vec3> predicted{};
  for (std::size_t i = 0; i < own_keys.size(); ++i) {
    mirrored.lookup(own_keys[i], predicted);
    for (std::size_t j = 1; j < joint_count; ++j) offset[j] += own_poses[i][j] - predicted[j];
  }
  for (std::size_t j = 1; j < joint_count; ++j) {
    offset[j] *= options.mirror_offset / static_cast<double>(own_keys.size());
  }
  return offset;
}

void PosePrior::lookup(const Key& key, JointArray<Vec3>& pose) const noexcept {
  if (options_.method == PriorMethod::Linear) {
    lookup_linear(key, pose, nullptr);
  } else {
    lookup_knn(key, pose, nullptr);
  }
}

void PosePrior::lookup(const Key& key, JointArray<Vec3>& pose, JointArray<double>& lengths) const noexcept {
  JointArray<double>* out = has_lengths_ ? &lengths : nullptr;
  if (options_.method == PriorMethod::Linear) {
    lookup_linear(key, pose, out);
  } else {
    lookup_knn(key, pose, out);
  }
  if (out) clamp_lengths(lengths);
}

void PosePrior::clamp_lengths(JointArray<double>& lengths) const noexcept {
  for (std::size_t j = 0; j + 1 < joint_count_; ++j) {
    lengths[j] = std::clamp(lengths[j], length_min_[j], length_max_[j]);
  }
}

void PosePrior::lookup_knn(const Key& key, JointArray<Vec3>& pose, JointArray<double>* lengths) const noexcept {
  std::array<double, kMaxNeighbours> best_d{};
  std::array<std::size_t, kMaxNeighbours> best_i{};
  const std::size_t k = std::min(options_.neighbours, keys_.size());
  std::size_t filled = 0;
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    const double d = (keys_[i] - key).squaredNorm();
    if (filled == k && d >= best_d[k - 1]) continue;
    std::size_t pos = filled < k ? filled++ : k - 1;
    while (pos > 0 && best_d[pos - 1] > d) {  // insertion into the sorted top-k
      best_d[pos] = best_d[pos - 1];
      best_i[pos] = best_i[pos - 1];
      --pos;
    }
    best_d[pos] = d;
    best_i[pos] = i;
  }
  const std::size_t segments = joint_count_ > 0 ? joint_count_ - 1 : 0;
  for (std::size_t j = 0; j < joint_count_; ++j) pose[j].setZero();
  if (lengths) std::fill_n(lengths->begin(), segments, 0.0);
  double wsum = 0.0;
  Key mean_key = Key::Zero();
  for (std::size_t n = 0; n < filled; ++n) {
    const double w = 1.0 / (std::sqrt(best_d[n]) + 1e-3);
    wsum += w;
    mean_key += w * keys_[best_i[n]];
    for (std::size_t j = 0; j < joint_count_; ++j) pose[j] += w * poses_[best_i[n]][j];
    if (lengths) {
      for (std::size_t j = 0; j < segments; ++j) (*lengths)[j] += w * lengths_[best_i[n]][j];
    }
  }
  if (!(wsum > 0.0)) return;
  for (std::size_t j = 0; j < joint_count_; ++j) pose[j] /= wsum;
  if (lengths) {
    for (std::size_t j = 0; j < segments; ++j) (*lengths)[j] /= wsum;
  }
  if (!linear_ready_) return;
  // First-order interpolation: the affine map's slope carries the mean pose from the
  // neighbours' mean key part of the way to the query.
  Eigen::Matrix<double, kKeySize + 1, 1> a;
  a << options_.knn_slope * (key - mean_key / wsum), 0.0;
  // The toe's height only picks the neighbours: through the slope it raised knee and heel
  // means (docs/accuracy.md, "Thesis prior (session 13)", round 2).
  a.segment<kKeySize - kMotionSize>(kMotionSize).setZero();
  for (std::size_t j = 0; j < joint_count_; ++j) {
    for (int c = 0; c < 3; ++c) pose[j](c) += coef_[3 * j + static_cast<std::size_t>(c)].dot(a);
  }
  if (lengths) {
    for (std::size_t j = 0; j < segments; ++j) (*lengths)[j] += coef_[kLengthCoef + j].dot(a);
  }
}

void PosePrior::lookup_linear(const Key& key, JointArray<Vec3>& pose, JointArray<double>* lengths) const noexcept {
  Eigen::Matrix<double, kKeySize + 1, 1> a;
  a << key, 1.0;
  for (std::size_t j = 0; j < joint_count_; ++j) {
    for (int c = 0; c < 3; ++c) pose[j](c) = coef_[3 * j + static_cast<std::size_t>(c)].dot(a);
  }
  if (lengths) {
    for (std::size_t j = 0; j + 1 < joint_count_; ++j) (*lengths)[j] = coef_[kLengthCoef + j].dot(a);
  }
}

}  // namespace legik
