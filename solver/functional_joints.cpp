#include "solver/functional_joints.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace legik {
namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct NormalEquations {
  Mat6 m = Mat6::Zero();  //!< A^T A / N
  Vec6 r = Vec6::Zero();  //!< A^T y / N
};

NormalEquations normal_equations(std::span<const RigidPose> a, std::span<const RigidPose> b) {
  if (a.size() != b.size() || a.size() < 10) {
    throw std::invalid_argument("functional joint: needs 10 or more frames with both segments fitted, has " +
                                std::to_string(std::min(a.size(), b.size())));
  }
  NormalEquations n;
  for (std::size_t f = 0; f < a.size(); ++f) {
    Eigen::Matrix<double, 3, 6> row;
    row.leftCols<3>() = a[f].rotation;
    row.rightCols<3>() = -b[f].rotation;
    const Vec3 y = b[f].translation - a[f].translation;
    n.m += row.transpose() * row;
    n.r += row.transpose() * y;
  }
  const double count = static_cast<double>(a.size());
  n.m /= count;
  n.r /= count;
  return n;
}

FunctionalJoint solve(std::span<const RigidPose> a, std::span<const RigidPose> b, bool hinge) {
  const NormalEquations n = normal_equations(a, b);
  const Eigen::SelfAdjointEigenSolver<Mat6> eig(n.m);  // eigenvalues ascending
  const Vec6 lambda = eig.eigenvalues().cwiseMax(0.0);
  Vec6 x = Vec6::Zero();
  for (int i = hinge ? 1 : 0; i < 6; ++i) {
    if (lambda(i) > 1e-12) x += eig.eigenvectors().col(i) * (eig.eigenvectors().col(i).dot(n.r) / lambda(i));
  }
  FunctionalJoint j;
  j.in_a = x.head<3>();
  j.in_b = x.tail<3>();
  const Vec6 axis = eig.eigenvectors().col(0);
  j.axis_a = axis.head<3>().normalized();
  j.axis_b = axis.tail<3>().normalized();
  j.excitation_ball = std::sqrt(2.0 * lambda(0));
  j.excitation_hinge = std::sqrt(2.0 * lambda(1));
  double sum = 0.0;
  for (std::size_t f = 0; f < a.size(); ++f) sum += (a[f].to_world(j.in_a) - b[f].to_world(j.in_b)).squaredNorm();
  j.rms_residual = std::sqrt(sum / static_cast<double>(a.size()));
  return j;
}

}  // namespace

FunctionalJoint fit_score(std::span<const RigidPose> a, std::span<const RigidPose> b) { return solve(a, b, false); }
FunctionalJoint fit_sara(std::span<const RigidPose> a, std::span<const RigidPose> b) { return solve(a, b, true); }

}  // namespace legik
