#include "solver/rigid_fit.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

namespace legik {
namespace {

//! The Kabsch rotation (local -> world) of h = sum (local_i - lc)(world_i - wc)^T from the closed-form
//! eigenvectors of h^T h (Eigen's computeDirect) rather than an iterative SVD: with h = U S V^T,
//! h^T h = V S^2 V^T and h v_i = s_i u_i, so the two largest singular pairs give u1, u2, v1, v2;
//! u3 = u1 x u2 and v3 = v1 x v2 make both proper, and V U^T is then the best proper rotation
//! (the signed SVD: no reflection case to handle). The rank-2 h of three markers is no special
//! case. Squaring h squares its condition, so false when s2 < 1e-3 s1 (nearly collinear
//! markers): the SVD decides those.
bool kabsch_direct(const Mat3& h, Mat3& rotation) noexcept {
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(h.transpose() * h);
  const Vec3& lambda = eig.eigenvalues();  // ascending
  if (!(lambda(1) > 1e-6 * lambda(2))) return false;
  const Vec3 v1 = eig.eigenvectors().col(2).normalized();
  const Vec3 v2 = (eig.eigenvectors().col(1) - v1.dot(eig.eigenvectors().col(1)) * v1).normalized();
  const Vec3 u1 = (h * v1).normalized();
  const Vec3 hv2 = h * v2;
  const Vec3 u2 = (hv2 - u1.dot(hv2) * u1).normalized();
  Mat3 v;
  v << v1, v2, v1.cross(v2);
  Mat3 u;
  u << u1, u2, u1.cross(u2);
  Mat3 r = v * u.transpose();
  // computeDirect's eigenvectors are good to about 1e-5 on some clusters; one Newton step on
  // tr(R h) (what Kabsch maximises) about r squares that error: with k = r h, R = exp([w]x) r,
  // tr(R h) ~ tr(k) + g.w - w^T (tr(k) I - sym(k)) w / 2, g the axial vector of k - k^T.
  const Mat3 k = r * h;
  const Vec3 g(k(1, 2) - k(2, 1), k(2, 0) - k(0, 2), k(0, 1) - k(1, 0));
  const Mat3 hess = k.trace() * Mat3::Identity() - 0.5 * (k + k.transpose());
  const Vec3 w = hess.inverse() * g;  // symmetric positive definite here: closed-form 3x3
  const double angle = w.norm();
  if (angle > 0.0) r = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() * r;
  if (!r.allFinite()) return false;
  rotation = r;
  return true;
}

}  // namespace

bool fit_rigid(const RigidTemplate& tmpl, const JointArray<Vec3>& world, RigidPose& pose) noexcept {
  Vec3 lc = Vec3::Zero();
  Vec3 wc = Vec3::Zero();
  int n = 0;
  for (std::size_t i = 0; i < tmpl.count; ++i) {
    if (!all_finite(world[i])) continue;
    lc += tmpl.local[i];
    wc += world[i];
    ++n;
  }
  if (n < 3) return false;
  lc /= n;
  wc /= n;
  Mat3 h = Mat3::Zero();
  for (std::size_t i = 0; i < tmpl.count; ++i) {
    if (!all_finite(world[i])) continue;
    h += (tmpl.local[i] - lc) * (world[i] - wc).transpose();
  }
  if (kabsch_direct(h, pose.rotation)) {
    pose.translation = wc - pose.rotation * lc;
    return true;
  }
  const Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 s = svd.singularValues();
  if (!(s(1) > 1e-9 * std::max(1.0, s(0)))) return false;  // collinear or NaN
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  pose.rotation = svd.matrixV() * d * svd.matrixU().transpose();
  pose.translation = wc - pose.rotation * lc;
  return true;
}

double median(std::span<double> values) {
  if (values.empty()) return std::nan("");
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2 == 1) return *mid;
  const double hi = *mid;
  const double lo = *std::max_element(values.begin(), mid);
  return 0.5 * (lo + hi);
}

Vec3 median(std::span<const Vec3> points) {
  Vec3 out;
  std::vector<double> c(points.size());
  for (int k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < points.size(); ++i) c[i] = points[i](k);
    out(k) = median(c);
  }
  return out;
}

RigidTemplate build_template(const std::vector<JointArray<Vec3>>& samples, std::size_t count) {
  if (samples.empty()) throw std::invalid_argument("rigid template: no calibration frames");
  if (count < 3 || count > kMaxChainJoints) {
    throw std::invalid_argument("rigid template: needs 3.." + std::to_string(kMaxChainJoints) +
                                " markers, has " + std::to_string(count));
  }
  RigidTemplate reference;
  reference.count = count;
  Vec3 c = Vec3::Zero();
  for (std::size_t i = 0; i < count; ++i) c += samples.front()[i];
  c /= static_cast<double>(count);
  for (std::size_t i = 0; i < count; ++i) reference.local[i] = samples.front()[i] - c;
  std::vector<std::vector<Vec3>> aligned(count);
  for (const JointArray<Vec3>& frame : samples) {
    RigidPose pose;
    if (!fit_rigid(reference, frame, pose)) continue;
    for (std::size_t i = 0; i < count; ++i) aligned[i].push_back(pose.to_local(frame[i]));
  }
  if (aligned.front().empty()) {
    throw std::invalid_argument("rigid template: the cluster is degenerate (collinear markers)");
  }
  RigidTemplate out;
  out.count = count;
  for (std::size_t i = 0; i < count; ++i) out.local[i] = median(aligned[i]);
  return out;
}

namespace {
//! Root mean square of |p - centre| - radius over `points` (not empty).
double rms_residual(std::span<const Vec3> points, const Vec3& centre, double radius) noexcept {
  double sq = 0.0;
  for (const Vec3& p : points) {
    const double e = (p - centre).norm() - radius;
    sq += e * e;
  }
  return std::sqrt(sq / static_cast<double>(points.size()));
}
}  // namespace

SphereFit fit_sphere(std::span<const Vec3> points, const Vec3& guess, double guess_sigma,
                     double point_sigma) {
  if (points.size() < 4) {
    throw std::invalid_argument("sphere fit: needs at least 4 points, has " +
                                std::to_string(points.size()));
  }
  const double prior_w = 1.0 / (guess_sigma * guess_sigma);
  const double point_w = 1.0 / (point_sigma * point_sigma);
  Vec3 c = guess;
  std::vector<double> dist(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) dist[i] = (points[i] - c).norm();
  double r = median(dist);
  for (int iter = 0; iter < 50; ++iter) {
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (const Vec3& p : points) {
      const Vec3 d = c - p;
      const double len = d.norm();
      if (len < 1e-12) continue;
      Eigen::Vector4d j;
      j << d / len, -1.0;
      jtj += point_w * j * j.transpose();
      jtr += point_w * j * (len - r);
    }
    jtj.topLeftCorner<3, 3>() += prior_w * Mat3::Identity();
    jtr.head<3>() += prior_w * (c - guess);
    const Eigen::Vector4d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) break;
    c += step.head<3>();
    r += step(3);
    if (step.norm() < 1e-9) break;
  }
  return {c, r, rms_residual(points, c, r)};
}

SphereFit pin_to_excitation(std::span<const Vec3> points, const SphereFit& fit, const Vec3& guess,
                            double theta) {
  if (points.empty()) throw std::invalid_argument("pin_to_excitation: no points");
  const double n = static_cast<double>(points.size());
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : points) mean += (p - fit.centre).normalized();
  mean /= n;
  Mat3 cov = Mat3::Zero();
  for (const Vec3& p : points) {
    const Vec3 d = (p - fit.centre).normalized() - mean;
    cov += d * d.transpose();
  }
  cov /= n;
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
  const double t8 = std::pow(theta, 8);
  Vec3 keep;
  for (int i = 0; i < 3; ++i) {
    const double s8 = std::pow(std::max(eig.eigenvalues()(i), 0.0), 4);  // eigenvalue = s^2
    keep(i) = s8 + t8 > 0.0 ? s8 / (s8 + t8) : 1.0;
  }
  const Mat3& v = eig.eigenvectors();
  SphereFit out;
  out.centre = guess + v * keep.asDiagonal() * v.transpose() * (fit.centre - guess);
  double sum = 0.0;
  for (const Vec3& p : points) sum += (p - out.centre).norm();
  out.radius = sum / n;
  out.rms_residual = rms_residual(points, out.centre, out.radius);
  return out;
}

}  // namespace legik
