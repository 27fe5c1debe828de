#include "solver/knee_bend.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

namespace {
//! exp(-e) for e >= 0 in single precision (relative error ~2e-7; 0 beyond e = 80), branch-free:
//! 2^(-e log2 e) split into an integer power, set in the exponent bits, and a fraction in
//! [-0.5, 0.5] by its degree-6 Taylor polynomial (the coefficients are (ln 2)^k / k!).
constexpr float kExpCoef[7] = {1.0f, 6.9314718e-1f, 2.4022651e-1f, 5.5504109e-2f,
                               9.6181291e-3f, 1.3333558e-3f, 1.5403530e-4f};
constexpr float kLog2e = 1.44269504f;
constexpr float kExpCap = 80.0f;
//! Adding and subtracting 1.5 * 2^23 rounds a float (|x| < 2^22) to the nearest integer.
constexpr float kRound = 12582912.0f;

[[maybe_unused]] inline float exp_neg(float e) noexcept {
  const float x = -std::min(e, kExpCap) * kLog2e;
  const float n = (x + kRound) - kRound;
  const float f = x - n;
  float p = kExpCoef[6];
  for (int i = 5; i >= 0; --i) p = p * f + kExpCoef[i];
  const auto bits = static_cast<std::int32_t>(n + 127.0f) << 23;  // 2^n, n in [-116, 0]
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

#if defined(__SSE2__)
//! The same, four at a time.
inline __m128 exp_neg(__m128 e) noexcept {
  const __m128 x = _mm_mul_ps(_mm_min_ps(e, _mm_set1_ps(kExpCap)), _mm_set1_ps(-kLog2e));
  const __m128 n = _mm_sub_ps(_mm_add_ps(x, _mm_set1_ps(kRound)), _mm_set1_ps(kRound));
  const __m128 f = _mm_sub_ps(x, n);
  __m128 p = _mm_set1_ps(kExpCoef[6]);
  for (int i = 5; i >= 0; --i) p = _mm_add_ps(_mm_mul_ps(p, f), _mm_set1_ps(kExpCoef[i]));
  const __m128i bits = _mm_slli_epi32(_mm_add_epi32(_mm_cvtps_epi32(n), _mm_set1_epi32(127)), 23);
  return _mm_mul_ps(p, _mm_castsi128_ps(bits));
}
#endif
}  // namespace

Vec3 ResidualKernel::predict(const Mat3& pelvis, const Vec3& u, double flex) const noexcept {
  if (empty()) return Vec3::Zero();
  const Features zd = (kernel_features(pelvis, u, flex) - mean).cwiseProduct(inv_scale);
  const float z[kKernelFeatures] = {static_cast<float>(zd(0)), static_cast<float>(zd(1)),
                                    static_cast<float>(zd(2)), static_cast<float>(zd(3))};
  const float g = static_cast<float>(gamma);
  const float* c[kKernelFeatures] = {packed.row(0).data(), packed.row(1).data(),
                                     packed.row(2).data(), packed.row(3).data()};
  const float* w[3] = {packed.row(4).data(), packed.row(5).data(), packed.row(6).data()};
  const Eigen::Index cols = packed.cols();
  Vec3 sum = Vec3::Zero();
#if defined(__SSE2__)
  // Four centres at a time (x86-64 always has SSE2; GCC does not vectorise the scalar loop).
  __m128 acc[3] = {_mm_setzero_ps(), _mm_setzero_ps(), _mm_setzero_ps()};
  for (Eigen::Index i = 0; i < cols; i += 4) {
    __m128 r2 = _mm_setzero_ps();
    for (int k = 0; k < kKernelFeatures; ++k) {
      const __m128 d = _mm_sub_ps(_mm_loadu_ps(c[k] + i), _mm_set1_ps(z[k]));
      r2 = _mm_add_ps(r2, _mm_mul_ps(d, d));
    }
    const __m128 k = exp_neg(_mm_mul_ps(_mm_set1_ps(g), r2));
    for (int o = 0; o < 3; ++o) acc[o] = _mm_add_ps(acc[o], _mm_mul_ps(k, _mm_loadu_ps(w[o] + i)));
  }
  for (int o = 0; o < 3; ++o) {
    alignas(16) float lanes[4];
    _mm_store_ps(lanes, acc[o]);
    sum(o) = (static_cast<double>(lanes[0]) + lanes[1]) + (static_cast<double>(lanes[2]) + lanes[3]);
  }
#else
  for (Eigen::Index i = 0; i < cols; ++i) {
    float r2 = 0.0f;
    for (int k = 0; k < kKernelFeatures; ++k) {
      const float d = c[k][i] - z[k];
      r2 += d * d;
    }
    const float k = exp_neg(g * r2);
    for (int o = 0; o < 3; ++o) sum(o) += static_cast<double>(k * w[o][i]);
  }
#endif
  return sum.cwiseMax(lo).cwiseMin(hi);
}

ResidualKernel fit_residual_kernel(std::span<const BendSample> samples,
                                   std::span<const Vec3> residuals, double width, const Vec3& ridge) {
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
  Eigen::MatrixXd r(n, 3);
  m.lo = m.hi = residuals[pick(0)];
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3& v = residuals[pick(i)];
    r.row(i) = v.transpose();
    m.lo = m.lo.cwiseMin(v);
    m.hi = m.hi.cwiseMax(v);
  }
  // One factorisation per distinct ridge (the outputs sharing one are solved together).
  m.weights.resize(3, n);
  std::array<bool, 3> done{};
  for (int o = 0; o < 3; ++o) {
    if (done[static_cast<std::size_t>(o)]) continue;
    Eigen::MatrixXd g = gram;
    g.diagonal().array() += ridge(o);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(g);
    for (int p = o; p < 3; ++p) {
      if (ridge(p) != ridge(o)) continue;
      m.weights.row(p) = ldlt.solve(r.col(p)).transpose();
      done[static_cast<std::size_t>(p)] = true;
    }
  }
  m.centres = std::move(x);
  const Eigen::Index padded = (n + kKernelLanes - 1) / kKernelLanes * kKernelLanes;
  m.packed.setZero(kKernelFeatures + 3, padded);
  m.packed.topRows<kKernelFeatures>().rightCols(padded - n).setConstant(1e3f);  // exp(-huge) = 0
  m.packed.topLeftCorner(kKernelFeatures, n) = m.centres.cast<float>();
  m.packed.bottomLeftCorner(3, n) = m.weights.cast<float>();
  return m;
}

double AnkleHinge::bend_angle(const Mat3& foot, const Vec3& u, double dist, double along,
                              double radial, const Vec3& ref) const noexcept {
  if (empty()) return 0.0;
  const Vec3 n = foot * normal;
  const Vec3 q = -dist * (foot.transpose() * u);  // the hip from the ankle, foot frame
  const double c = offset(0) + offset.tail<3>().dot(q);
  // Knee = hip + along u + radial (cos phi ref + sin phi u x ref); on the plane:
  // n . (knee - ankle) = (along - dist) n . u + radial (n1 cos phi + n2 sin phi) = c.
  const double n1 = n.dot(ref);
  const double n2 = n.dot(u.cross(ref));
  const double m = std::hypot(n1, n2);
  if (!(m > 1e-6) || !(radial > 1e-6)) return 0.0;
  const double ratio = (c - (along - dist) * n.dot(u)) / (radial * m);
  const double psi = std::atan2(n2, n1);
  const double delta = std::acos(std::clamp(ratio, -1.0, 1.0));
  const double a = std::remainder(psi + delta, 2.0 * std::numbers::pi);
  const double b = std::remainder(psi - delta, 2.0 * std::numbers::pi);
  return std::abs(a) < std::abs(b) ? a : b;
}

AnkleHinge fit_ankle_hinge(std::span<const Vec3> knee, std::span<const Vec3> hip, double ridge) {
  if (knee.size() != hip.size()) {
    throw std::invalid_argument("ankle hinge: " + std::to_string(knee.size()) +
                                " knee samples but " + std::to_string(hip.size()) + " hip samples");
  }
  AnkleHinge h;
  if (knee.size() < 10) return h;
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& p : knee) scatter += p * p.transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(scatter);
  h.normal = eig.eigenvectors().col(0).normalized();
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d atb = Eigen::Vector4d::Zero();
  for (std::size_t i = 0; i < knee.size(); ++i) {
    Eigen::Vector4d x;
    x << 1.0, hip[i];
    ata += x * x.transpose();
    atb += x * h.normal.dot(knee[i]);
  }
  ata.diagonal().tail<3>().array() += ridge * static_cast<double>(knee.size());
  ata(0, 0) += 1e-12;
  h.offset = ata.ldlt().solve(atb);
  return h;
}

Vec3 FootKneeMap::predict(const Vec3& hip) const noexcept {
  if (!fitted) return Vec3::Zero();
  return weights.col(0) + weights.rightCols<3>() * hip;
}

double extension_weight(double flex, double lo, double hi, double span) noexcept {
  if (!(hi > lo) || !(span > 0.0)) return 1.0;
  const double t = std::clamp((flex - lo) / (span * (hi - lo)), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

FootKneeMap fit_foot_knee_map(std::span<const Vec3> knee, std::span<const Vec3> hip,
                              std::span<const double> flex, double span, double floor,
                              double ridge) {
  if (knee.size() != hip.size() || knee.size() != flex.size()) {
    throw std::invalid_argument("foot knee map: " + std::to_string(knee.size()) + " knee, " +
                                std::to_string(hip.size()) + " hip and " +
                                std::to_string(flex.size()) + " flexion samples");
  }
  FootKneeMap m;
  if (knee.size() < 10 || !(span > 0.0)) return m;
  const auto [lo, hi] = std::minmax_element(flex.begin(), flex.end());
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, 3> atb = Eigen::Matrix<double, 4, 3>::Zero();
  double total = 0.0;
  for (std::size_t i = 0; i < knee.size(); ++i) {
    const double w = 1.0 - extension_weight(flex[i], *lo, *hi, span) + floor;
    Eigen::Vector4d x;
    x << 1.0, hip[i];
    ata += w * x * x.transpose();
    atb += w * x * knee[i].transpose();
    total += w;
  }
  ata.diagonal().tail<3>().array() += ridge * total;
  ata(0, 0) += 1e-12;
  m.weights = ata.ldlt().solve(atb).transpose();
  m.fitted = true;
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
