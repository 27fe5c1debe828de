#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "solver/types.hpp"

namespace legik {

//! A rigid transform: world = rotation * local + translation (metres).
struct RigidPose {
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();
  [[nodiscard]] Vec3 to_world(const Vec3& local) const noexcept {
    return rotation * local + translation;
  }
  [[nodiscard]] Vec3 to_local(const Vec3& world) const noexcept {
    return rotation.transpose() * (world - translation);
  }
};

//! A rigid marker cluster in its own frame (centroid at the origin), built once at calibration.
struct RigidTemplate {
  std::size_t count = 0;
  JointArray<Vec3> local{};
};

//! Least-squares rigid fit (Kabsch) of `tmpl` onto the visible `world` points (visible[i] false
//! or a NaN point = left out). False (and `pose` untouched) with fewer than 3 visible points or
//! a degenerate (collinear) configuration. Fixed-size: allocates nothing.
bool fit_rigid(const RigidTemplate& tmpl, const JointArray<Vec3>& world, RigidPose& pose) noexcept;

//! The template of a cluster observed over frames (samples[f][i] = marker i in frame f, all
//! finite): every frame is aligned to the first, and each local coordinate is the median of the
//! aligned frames. Throws std::invalid_argument with no samples, or more than kMaxChainJoints
//! markers.
[[nodiscard]] RigidTemplate build_template(const std::vector<JointArray<Vec3>>& samples,
                                           std::size_t count);

//! Median of `values` (reordered in place); NaN when empty.
[[nodiscard]] double median(std::span<double> values);
//! Per-coordinate median of `points`; NaN when empty.
[[nodiscard]] Vec3 median(std::span<const Vec3> points);

//! A sphere through points: the centre that makes |p - centre| most nearly constant.
struct SphereFit {
  Vec3 centre = Vec3::Zero();
  double radius = 0.0;
  double rms_residual = 0.0;  //!< metres
};

//! Geometric sphere fit (Gauss-Newton) with a weak prior pulling the centre toward `guess` with
//! standard deviation `guess_sigma` metres, against a per-point residual sigma of `point_sigma`.
//! The prior settles the directions the motion does not excite (an arc fixes a circle, not a
//! sphere). Throws std::invalid_argument with fewer than 4 points.
[[nodiscard]] SphereFit fit_sphere(std::span<const Vec3> points, const Vec3& guess,
                                   double guess_sigma, double point_sigma = 0.002);

//! The sphere `fit` of `points` moved toward `guess` along the directions the points do not
//! sweep: with s_i^2 the eigenvalues of the covariance of the unit directions (p - centre) /
//! |p - centre| (s_i: the angular spread, radians, along eigenvector v_i), the centre's offset
//! from the guess keeps the fraction s_i^8 / (s_i^8 + theta^8) of its v_i component (a steep smooth
//! step at `theta` radians), and the radius becomes the mean distance of the points from the new
//! centre. A direction swept well beyond theta keeps the fit, one hardly swept takes the guess.
//! Throws std::invalid_argument with no points.
[[nodiscard]] SphereFit pin_to_excitation(std::span<const Vec3> points, const SphereFit& fit,
                                          const Vec3& guess, double theta);

}  // namespace legik
