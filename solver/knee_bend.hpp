#pragma once

// Internal to legik_solver: how the tracked model places the knee marker about the hip-ankle
// line (its bend direction and how far the leg may extend), all calibrated from the window.

#include <span>
#include <vector>

#include "solver/chain.hpp"
#include "solver/types.hpp"
#include <Eigen/Core>

namespace legik {

//! sqrt(l1 + l2 - d): grows like the knee's distance from the hip-ankle line (steep near full
//! extension, where the bend angle changes fastest), so the laws below stay smooth.
[[nodiscard]] double flexion_measure(const Chain& chain, double dist) noexcept;

//! One calibration sample of the knee marker about the hip-ankle line.
struct BendSample {
  Mat3 pelvis;       //!< pelvis body rotation
  Mat3 foot;         //!< foot body rotation
  Vec3 axis;         //!< unit hip -> ankle direction
  Vec3 direction;    //!< unit direction of the knee marker from that line (perpendicular to it)
  double flex = 0.0; //!< flexion_measure() of the sample
};

//! The knee marker's bend direction about the hip-ankle line u: angle phi(d) = c0 + c1 d + c2 d^2
//! (d = flexion_measure()) from the reference axis `ref_local` of one rigid body projected off u.
struct BendLaw {
  Vec3 ref_local = Vec3::UnitX();
  Eigen::Vector3d coef = Eigen::Vector3d::Zero();

  [[nodiscard]] Vec3 predict(const Mat3& rotation, const Vec3& u, double flex) const noexcept;
};
//! Fits a BendLaw against the pelvis (`use_foot` false) or the foot body: the reference is the
//! mean direction in the body frame; the angle law by ridge-damped least squares.
[[nodiscard]] BendLaw fit_bend_law(std::span<const BendSample> samples, bool use_foot);

//! The bend direction as an affine map, in the pelvis frame, of the hip-ankle direction and the
//! foot's orientation (both in the pelvis frame) and the flexion measure: it follows the thigh's
//! axial rotation, which neither body's law alone sees.
inline constexpr int kBendFeatures = 11;
struct BendRegression {
  Eigen::Matrix<double, 3, kBendFeatures> weights = Eigen::Matrix<double, 3, kBendFeatures>::Zero();

  [[nodiscard]] Vec3 predict(const Mat3& pelvis, const Mat3& foot, const Vec3& u,
                             double flex) const noexcept;
};
//! Ridge least squares (penalty `ridge` per sample on every weight but the constant).
[[nodiscard]] BendRegression fit_bend_regression(std::span<const BendSample> samples, double ridge);

//! The largest hip-ankle distance at which the knee marker stays `radial` from the hip-ankle
//! line with the chain's lengths: sqrt(l1^2 - r^2) + sqrt(l2^2 - r^2).
[[nodiscard]] double extended_reach(const Chain& chain, double radial) noexcept;

//! The `fraction` quantile (nearest rank, 0 = minimum) of `values`; NaN when empty.
[[nodiscard]] double quantile(std::vector<double> values, double fraction);

}  // namespace legik
