#pragma once

// Internal to legik_solver: how the tracked model places the knee marker about the hip-ankle
// line (its bend direction and how far the leg may extend), all calibrated from the window.

#include <cstddef>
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

//! The knee marker's offset from the rigid chain's apex as (along the hip-ankle line, away from
//! it), an affine map of BendRegression's features: the chain keeps the calibrated l1, l2, but
//! the marker's distances to the hip and ankle centres do not stay fixed (skin over the condyle,
//! a marker off the flexion axis); on osim/walking2 its distance to the ankle centre is 1-1.5 cm
//! shorter in loaded stance than in swing at the same hip-ankle distance (docs/accuracy.md).
//! predict() clamps each component to the range of the offsets it was fitted to.
struct OffsetRegression {
  Eigen::Matrix<double, 2, kBendFeatures> weights = Eigen::Matrix<double, 2, kBendFeatures>::Zero();
  Vec2 lo = Vec2::Zero();  //!< smallest fitted offset, per component
  Vec2 hi = Vec2::Zero();  //!< largest fitted offset, per component

  [[nodiscard]] Vec2 predict(const Mat3& pelvis, const Mat3& foot, const Vec3& u,
                             double flex) const noexcept;
};
//! Ridge least squares of `offsets[i]` on the features of `samples[i]` (penalty `ridge` per
//! sample on every weight but the constant). Throws std::invalid_argument when the sizes differ.
[[nodiscard]] OffsetRegression fit_offset_regression(std::span<const BendSample> samples,
                                                     std::span<const Vec2> offsets, double ridge);

//! A nonlinear correction on top of the affine fits above: Gaussian-kernel ridge regression of
//! the window's residuals of (the bend angle about u, the offset along u, the offset away from
//! u) on the hip-ankle direction in the pelvis frame and the flexion measure, each standardised
//! over the window. Near a window pose it adds what the affine maps missed there; far from every
//! window pose it fades to zero (the affine fits alone). predict() clamps each component to the
//! range of the residuals it was fitted to and does not allocate.
inline constexpr int kKernelFeatures = 4;
//! At most this many window samples become kernel centres (evenly thinned beyond): bounds the
//! calibration's O(n^3) fit and the per-frame O(n) sum. The shared and held-out trials' windows
//! have 66-447 samples per leg (316 with mirroring); a live window at 1000 Hz has thousands. On
//! those trials 200-500 give the same knee-marker means and maxima to 0.1 mm (150 starts to
//! move them: docs/accuracy.md, "session 10"); 250 keeps a margin and halves legikd's per-frame
//! kernel cost at high rates against 500.
inline constexpr std::size_t kMaxKernelSamples = 250;
//! predict()'s SIMD width (SSE2: four floats); the packed columns are a multiple of it.
inline constexpr int kKernelLanes = 4;
struct ResidualKernel {
  using Features = Eigen::Matrix<double, kKernelFeatures, 1>;
  Eigen::Matrix<double, kKernelFeatures, Eigen::Dynamic> centres;  //!< standardised window samples
  Eigen::Matrix<double, 3, Eigen::Dynamic> weights;                //!< per sample, per output
  Features mean = Features::Zero();       //!< of the window's features
  Features inv_scale = Features::Zero();  //!< 1 / standard deviation (0: a constant feature)
  double gamma = 0.0;                     //!< 1 / (2 width^2)
  Vec3 lo = Vec3::Zero();                 //!< smallest fitted residual, per component
  Vec3 hi = Vec3::Zero();                 //!< largest fitted residual, per component
  //! centres and weights in single precision, one row per feature / output, the columns padded
  //! to a multiple of kKernelLanes with far-away centres of weight 0: what predict() sums over
  //! (the per-frame sum is ~4x faster so; it agrees with the double one to ~1e-6 relative).
  Eigen::Matrix<float, kKernelFeatures + 3, Eigen::Dynamic, Eigen::RowMajor> packed;

  [[nodiscard]] bool empty() const noexcept { return centres.cols() == 0; }
  //! (angle in radians, along, away in metres); zero when empty().
  [[nodiscard]] Vec3 predict(const Mat3& pelvis, const Vec3& u, double flex) const noexcept;
};
//! Fits residuals[i] on samples[i] (at most kMaxKernelSamples of them): `width` is the
//! Gaussian's standard deviation in the standardised feature space, `ridge(o)` is added to the
//! kernel matrix's unit diagonal for output o (angle, along, away). Empty when width <= 0 or with
//! fewer than 10 samples. Throws std::invalid_argument when the sizes differ.
[[nodiscard]] ResidualKernel fit_residual_kernel(std::span<const BendSample> samples,
                                                 std::span<const Vec3> residuals, double width,
                                                 const Vec3& ridge);
//! The same ridge for every output.
[[nodiscard]] inline ResidualKernel fit_residual_kernel(std::span<const BendSample> samples,
                                                        std::span<const Vec3> residuals,
                                                        double width, double ridge) {
  return fit_residual_kernel(samples, residuals, width, Vec3::Constant(ridge));
}

//! The ankle as a hinge seen from the foot: with p the knee marker's offset from the ankle centre
//! and q the hip centre's (both in the foot body's frame), p stays near the plane normal . p =
//! c(q) through the ankle, c an affine function of q (the leg's plane tilting over the foot with
//! inversion, tibial rotation and skin). With the knee marker's circle about the hip-ankle line
//! (its distances from the hip and along the line known), the plane fixes the bend direction
//! geometrically, without the window's pelvis- or foot-frame bend laws (docs/accuracy.md,
//! "Tracked model (session 12)").
struct AnkleHinge {
  Vec3 normal = Vec3::Zero();                        //!< unit, foot frame; zero: no hinge
  Eigen::Vector4d offset = Eigen::Vector4d::Zero();  //!< c(q) = offset . (1, q), metres

  [[nodiscard]] bool empty() const noexcept { return normal.isZero(); }
  //! The angle (radians, about unit u = hip -> ankle, world) from unit `ref` (perpendicular to
  //! u) of the point at `along` along u from the hip and `radial` from the line that lies on the
  //! hinge plane: of the two such points the nearer to `ref`, the closest approach when the plane
  //! misses the circle. `foot`: the foot body's rotation; `dist`: the hip-ankle distance. Zero
  //! when empty() or the plane is parallel to the circle's axis.
  [[nodiscard]] double bend_angle(const Mat3& foot, const Vec3& u, double dist, double along,
                                  double radial, const Vec3& ref) const noexcept;
};
//! The plane through the origin nearest `knee` (the normal: least eigenvector of their scatter),
//! then the offset by ridge least squares of normal . knee[i] on (1, hip[i]) (penalty `ridge`
//! per sample on the hip weights). Empty with fewer than 10 samples. Throws
//! std::invalid_argument when the sizes differ.
[[nodiscard]] AnkleHinge fit_ankle_hinge(std::span<const Vec3> knee, std::span<const Vec3> hip,
                                         double ridge);

//! Near full extension the knee marker's place about the hip-ankle line comes from a bend angle
//! that is ill-defined there (the knee close to the line): a small change of pose swings it. This
//! is an estimate that does not go through that angle: the knee marker's offset from the ankle
//! centre p as an affine map of the hip centre's offset q (both in the foot body's frame), p =
//! A (1, q), fitted with the window samples near extension weighted up (extension_weight).
struct FootKneeMap {
  Eigen::Matrix<double, 3, 4> weights = Eigen::Matrix<double, 3, 4>::Zero();
  bool fitted = false;

  [[nodiscard]] bool empty() const noexcept { return !fitted; }
  //! p for the hip's offset `hip` from the ankle centre (foot frame); zero when empty().
  [[nodiscard]] Vec3 predict(const Vec3& hip) const noexcept;
};
//! How far from full extension the flexion measure `flex` is, in [0, 1]: 0 at `lo` (the window's
//! straightest leg) and below, 1 from lo + span (hi - lo) up, a smoothstep between (0 when hi <= lo
//! or span <= 0: no blend).
[[nodiscard]] double extension_weight(double flex, double lo, double hi, double span) noexcept;
//! Weighted ridge least squares of `knee[i]` on (1, `hip[i]`): sample weight 1 - w + `floor`, w the
//! extension_weight() of `flex[i]` over the samples' own range with `span`; penalty `ridge` times
//! the total weight on the hip weights. Empty with fewer than 10 samples or span <= 0. Throws
//! std::invalid_argument when the sizes differ.
[[nodiscard]] FootKneeMap fit_foot_knee_map(std::span<const Vec3> knee, std::span<const Vec3> hip,
                                            std::span<const double> flex, double span, double floor,
                                            double ridge);

//! The offset (along u, away from u) of `point` from the apex of the triangle with sides l1, l2
//! (the chain's lengths) on the base hip -> hip + dist * u (u unit; dist > 0).
[[nodiscard]] Vec2 apex_offset(const Chain& chain, const Vec3& hip, const Vec3& u, double dist,
                               const Vec3& point) noexcept;

//! The largest hip-ankle distance at which the knee marker stays `radial` from the hip-ankle
//! line with the chain's lengths: sqrt(l1^2 - r^2) + sqrt(l2^2 - r^2).
[[nodiscard]] double extended_reach(const Chain& chain, double radial) noexcept;

//! The `fraction` quantile (nearest rank, 0 = minimum) of `values`; NaN when empty.
[[nodiscard]] double quantile(std::vector<double> values, double fraction);

}  // namespace legik
