#include "solver/knee_bend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace legik {
namespace {

//! ea: `ref` made perpendicular to u and normalised; eb = u x ea. False when `ref` is along u.
bool bend_basis(const Vec3& ref, const Vec3& u, Vec3& ea, Vec3& eb) noexcept {
  ea = ref - ref.dot(u) * u;
  const double n = ea.norm();
  if (!(n > 1e-6)) return false;
  ea /= n;
  eb = u.cross(ea);
  return true;
}

using BendFeatures = Eigen::Matrix<double, kBendFeatures, 1>;

BendFeatures bend_features(const Mat3& pelvis, const Mat3& foot, const Vec3& u,
                           double flex) noexcept {
  const Mat3 foot_in_pelvis = pelvis.transpose() * foot;
  BendFeatures x;
  x << 1.0, pelvis.transpose() * u, foot_in_pelvis.col(0), foot_in_pelvis.col(1), flex;
  return x;
}

// Ridge least squares of target(i) (Outputs values per sample) on the bend features of
// samples[i]: the penalty `ridge` per sample on every weight but the constant; returns the
// Outputs x kBendFeatures weights.
template <int Outputs, typename Target>
Eigen::Matrix<double, Outputs, kBendFeatures> ridge_fit(std::span<const BendSample> samples,
                                                        double ridge, const Target& target) {
  Eigen::Matrix<double, kBendFeatures, kBendFeatures> ata;
  ata.setZero();
  Eigen::Matrix<double, kBendFeatures, Outputs> atb;
  atb.setZero();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const BendSample& s = samples[i];
    const BendFeatures x = bend_features(s.pelvis, s.foot, s.axis, s.flex);
    ata += x * x.transpose();
    atb += x * target(i).transpose();
  }
  ata.diagonal().tail<kBendFeatures - 1>().array() += ridge * static_cast<double>(samples.size());
  ata(0, 0) += 1e-12;
  return ata.ldlt().solve(atb).transpose();
}

ResidualKernel::Features kernel_features(const Mat3& pelvis, const Vec3& u, double flex) noexcept {
  ResidualKernel::Features z;
  z << pelvis.transpose() * u, flex;
  return z;
}

}  // namespace

double flexion_measure(const Chain& chain, double dist) noexcept {
  return std::sqrt(std::max(chain.lengths[0] + chain.lengths[1] - dist, 0.0));
}

Vec3 BendLaw::predict(const Mat3& rotation, const Vec3& u, double flex) const noexcept {
  Vec3 ea, eb;
  if (!bend_basis(rotation * ref_local, u, ea, eb)) return Vec3::Zero();
  const double phi = coef(0) + flex * (coef(1) + flex * coef(2));
  return std::cos(phi) * ea + std::sin(phi) * eb;
}

BendLaw fit_bend_law(std::span<const BendSample> samples, bool use_foot) {
  BendLaw law;
  if (samples.empty()) return law;
  Vec3 mean = Vec3::Zero();
  double d0 = 0.0;
  for (const BendSample& s : samples) {
    mean += (use_foot ? s.foot : s.pelvis).transpose() * s.direction;
    d0 += s.flex;
  }
  if (mean.norm() > 1e-9) law.ref_local = mean.normalized();
  d0 /= static_cast<double>(samples.size());
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (const BendSample& s : samples) {
    Vec3 ea, eb;
    if (!bend_basis((use_foot ? s.foot : s.pelvis) * law.ref_local, s.axis, ea, eb)) continue;
    const double phi = std::atan2(s.direction.dot(eb), s.direction.dot(ea));
    const double x = s.flex - d0;
    const Eigen::Vector3d a(1.0, x, x * x);
    ata += a * a.transpose();
    atb += a * phi;
  }
  // Ridge damping: a narrow range of distances falls back to a constant angle.
  ata.diagonal() += Eigen::Vector3d(1e-9, 1e-6, 1e-8) * static_cast<double>(samples.size());
  const Eigen::Vector3d c = ata.ldlt().solve(atb);
  // Back from the centred variable x = d - d0 to d.
  law.coef << c(0) - c(1) * d0 + c(2) * d0 * d0, c(1) - 2.0 * c(2) * d0, c(2);
  return law;
}

Vec3 BendRegression::predict(const Mat3& pelvis, const Mat3& foot, const Vec3& u,
                             double flex) const noexcept {
  return pelvis * (weights * bend_features(pelvis, foot, u, flex));
}

BendRegression fit_bend_regression(std::span<const BendSample> samples, double ridge) {
  BendRegression m;
  m.weights = ridge_fit<3>(samples, ridge, [&](std::size_t i) -> Vec3 {
    return samples[i].pelvis.transpose() * samples[i].direction;
  });
  return m;
}

Vec2 OffsetRegression::predict(const Mat3& pelvis, const Mat3& foot, const Vec3& u,
                               double flex) const noexcept {
  const Vec2 off = weights * bend_features(pelvis, foot, u, flex);
  return off.cwiseMax(lo).cwiseMin(hi);
}

OffsetRegression fit_offset_regression(std::span<const BendSample> samples,
                                       std::span<const Vec2> offsets, double ridge) {
  if (samples.size() != offsets.size()) {
    throw std::invalid_argument("offset regression: " + std::to_string(samples.size()) +
                                " samples but " + std::to_string(offsets.size()) + " offsets");
  }
  OffsetRegression m;
  if (samples.empty()) return m;
  m.lo = offsets[0];
  m.hi = offsets[0];
  for (const Vec2& o : offsets) {
    m.lo = m.lo.cwiseMin(o);
    m.hi = m.hi.cwiseMax(o);
  }
  m.weights = ridge_fit<2>(samples, ridge, [&](std::size_t i) -> const Vec2& { return offsets[i]; });
  return m;
}

Vec3 ResidualKernel::predict(const Mat3& pelvis, const Vec3& u, double flex) const noexcept {
  if (empty()) return Vec3::Zero();
  const Features z = (kernel_features(pelvis, u, flex) - mean).cwiseProduct(inv_scale);
  Vec3 sum = Vec3::Zero();
  for (Eigen::Index i = 0; i < centres.cols(); ++i) {
    const double e = gamma * (centres.col(i) - z).squaredNorm();
    if (e < 30.0) sum += std::exp(-e) * weights.col(i);  // exp(-30) ~ 1e-13: nothing to add
  }
  return sum.cwiseMax(lo).cwiseMin(hi);
}

ResidualKernel fit_residual_kernel(std::span<const BendSample> samples,
                                   std::span<const Vec3> residuals, double width, double ridge) {
  if (samples.size() != residuals.size()) {
    throw std::invalid_argument("residual kernel: " + std::to_string(samples.size()) +
                                " samples but " + std::to_string(residuals.size()) + " residuals");
  }
  ResidualKernel m;
  if (!(width > 0.0) || samples.size() < 10) return m;
  // A long window (WholeTrial, or many seconds at a high rate) is thinned evenly to at most
  // kMaxKernelSamples centres: the fit is O(n^3) and predict() O(n).
  const std::size_t total = samples.size();
  const auto n = static_cast<Eigen::Index>(std::min(total, kMaxKernelSamples));
  auto pick = [&](Eigen::Index i) {
    return static_cast<std::size_t>(i) * total / static_cast<std::size_t>(n);
  };
  Eigen::Matrix<double, kKernelFeatures, Eigen::Dynamic> x(kKernelFeatures, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const BendSample& s = samples[pick(i)];
    x.col(i) = kernel_features(s.pelvis, s.axis, s.flex);
  }
  m.mean = x.rowwise().mean();
  x.colwise() -= m.mean;
  for (int k = 0; k < kKernelFeatures; ++k) {
    const double sd = std::sqrt(x.row(k).squaredNorm() / static_cast<double>(n));
    m.inv_scale(k) = sd > 1e-6 ? 1.0 / sd : 0.0;
  }
  x = m.inv_scale.asDiagonal() * x;
  m.gamma = 1.0 / (2.0 * width * width);
  Eigen::MatrixXd gram(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) {
      gram(i, j) = gram(j, i) = std::exp(-m.gamma * (x.col(i) - x.col(j)).squaredNorm());
    }
  }
  gram.diagonal().array() += ridge;
  Eigen::MatrixXd r(n, 3);
  m.lo = m.hi = residuals[pick(0)];
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3& v = residuals[pick(i)];
    r.row(i) = v.transpose();
    m.lo = m.lo.cwiseMin(v);
    m.hi = m.hi.cwiseMax(v);
  }
  m.weights = gram.ldlt().solve(r).transpose();
  m.centres = std::move(x);
  return m;
}

Vec2 apex_offset(const Chain& chain, const Vec3& hip, const Vec3& u, double dist,
                 const Vec3& point) noexcept {
  const double l1 = chain.lengths[0];
  const double l2 = chain.lengths[1];
  const double d = std::max(dist, 1e-9);
  const double along = std::clamp((l1 * l1 - l2 * l2 + d * d) / (2.0 * d), -l1, l1);
  const double radial = std::sqrt(std::max(l1 * l1 - along * along, 0.0));
  const Vec3 v = point - hip;
  const double a = v.dot(u);
  return {a - along, (v - a * u).norm() - radial};
}

double extended_reach(const Chain& chain, double radial) noexcept {
  const double l1 = chain.lengths[0];
  const double l2 = chain.lengths[1];
  const double r2 = radial * radial;
  return std::sqrt(std::max(l1 * l1 - r2, 0.0)) + std::sqrt(std::max(l2 * l2 - r2, 0.0));
}

double quantile(std::vector<double> values, double fraction) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(fraction, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  return values[static_cast<std::size_t>(std::lround(pos))];
}

}  // namespace legik
