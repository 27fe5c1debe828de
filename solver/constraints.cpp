#include "solver/constraints.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace legik {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kParallelSin = 1e-6;  // |sin| below which two unit directions count as parallel
constexpr int kMaxNewton = 64;  // never reached in practice (quadratic convergence)

//! Root s of F(s) = (n0 / (s + r0))^2 + (z1 / (s + 1))^2 - 1, n0 = r0 * z0, for a point outside
//! the ellipse with semi-axes e0 >= e1 > 0 (first quadrant; z = point / semi-axes, r0 = (e0/e1)^2,
//! the classic parametrisation of the distance to an ellipse). F is convex and decreasing for
//! s > -1, and F >= 0 at both lower bounds z1 - 1 and n0 - r0 (one term is 1 there), so Newton's
//! method from the larger of them rises monotonically to the root: a few steps instead of a
//! bisection to full precision.
double ellipse_root(double r0, double z0, double z1) noexcept {
  const double n0 = r0 * z0;
  double s = std::max(z1 - 1.0, n0 - r0);
  for (int i = 0; i < kMaxNewton; ++i) {
    const double a = n0 / (s + r0);
    const double b = z1 / (s + 1.0);
    const double f = a * a + b * b - 1.0;
    if (!(f > 0.0)) break;  // at the root (to rounding)
    const double slope = 2.0 * (a * a / (s + r0) + b * b / (s + 1.0));
    const double next = s + f / slope;
    if (!(next > s)) break;  // no representable progress
    s = next;
  }
  return s;
}

//! Nearest point on the first-quadrant arc of the ellipse x^2/e0^2 + y^2/e1^2 = 1, e0 >= e1 > 0,
//! to a point (y0, y1) >= 0 outside it.
Vec2 nearest_on_quarter(double e0, double e1, double y0, double y1) noexcept {
  if (y1 > 0.0) {
    if (y0 > 0.0) {
      const double z0 = y0 / e0;
      const double z1 = y1 / e1;
      const double r0 = (e0 / e1) * (e0 / e1);
      const double s = ellipse_root(r0, z0, z1);
      return {r0 * y0 / (s + r0), y1 / (s + 1.0)};
    }
    return {0.0, e1};
  }
  const double numer = e0 * y0;
  const double denom = e0 * e0 - e1 * e1;
  if (numer < denom) {
    const double x = numer / denom;
    return {e0 * x, e1 * std::sqrt(std::max(0.0, 1.0 - x * x))};
  }
  return {e0, 0.0};
}

//! Semi-axes (radians) of the quadrant that holds the swing.
Vec2 quadrant_axes(const Vec2& swing, const JointLimit& limit) noexcept {
  return {(swing.x() >= 0.0 ? limit.right_deg : limit.left_deg) * kDegToRad,
          (swing.y() >= 0.0 ? limit.up_deg : limit.down_deg) * kDegToRad};
}

Vec3 hinge_direction(double psi, const Vec3& reference, const SwingBasis& basis) noexcept {
  return std::cos(psi) * reference - std::sin(psi) * basis.up;
}

}  // namespace

SwingBasis swing_basis(const Vec3& reference, const Mat3& frame) noexcept {
  const Vec3 lateral = frame.col(0);
  Vec3 right = lateral - lateral.dot(reference) * reference;
  const double n = right.norm();
  if (n > kParallelSin) {
    right /= n;
  } else {
    right = reference.cross(Vec3(frame.col(1))).normalized();
  }
  return {right, right.cross(reference)};
}

Vec3 segment_reference(const JointArray<Vec3>& directions, std::size_t segment,
                       const Mat3& frame) noexcept {
  if (segment == 0) return -frame.col(2);
  return directions[segment - 1];
}

Vec2 swing_of(const Vec3& direction, const Vec3& reference, const SwingBasis& basis) noexcept {
  const double x = direction.dot(basis.right);
  const double y = direction.dot(basis.up);
  const double s = std::sqrt(x * x + y * y);  // no over/underflow to guard: |x|, |y| <= 1
  const double theta = std::atan2(s, direction.dot(reference));
  if (s < 1e-300) return {0.0, theta};  // straight (0) or exactly reversed (pi, taken as "up")
  return {theta * x / s, theta * y / s};
}

Vec3 direction_from_swing(const Vec2& swing, const Vec3& reference,
                          const SwingBasis& basis) noexcept {
  const double theta = swing.norm();
  if (theta < 1e-300) return reference;
  const double k = std::sin(theta) / theta;
  return std::cos(theta) * reference + k * (swing.x() * basis.right + swing.y() * basis.up);
}

Vec2 clamp_swing_to_cone(const Vec2& swing, const JointLimit& limit) noexcept {
  const Vec2 axes = quadrant_axes(swing, limit);
  const double ax = std::abs(swing.x());
  const double ay = std::abs(swing.y());
  const double sx = swing.x() >= 0.0 ? 1.0 : -1.0;
  const double sy = swing.y() >= 0.0 ? 1.0 : -1.0;
  if (axes.x() <= 0.0 || axes.y() <= 0.0) {  // degenerate ellipse: a segment of one axis
    return {sx * (axes.y() <= 0.0 ? std::min(ax, axes.x()) : 0.0),
            sy * (axes.x() <= 0.0 ? std::min(ay, axes.y()) : 0.0)};
  }
  const double q = (ax / axes.x()) * (ax / axes.x()) + (ay / axes.y()) * (ay / axes.y());
  if (q <= 1.0) return swing;
  // A circular quarter (the thesis's Table 2 cones are 10 degrees every way): the nearest point
  // is the radial one, no Newton iteration needed.
  if (axes.x() == axes.y()) return swing / std::sqrt(q);
  if (axes.x() >= axes.y()) {
    const Vec2 p = nearest_on_quarter(axes.x(), axes.y(), ax, ay);
    return {sx * p.x(), sy * p.y()};
  }
  const Vec2 p = nearest_on_quarter(axes.y(), axes.x(), ay, ax);
  return {sx * p.y(), sy * p.x()};
}

double cone_violation(const Vec2& swing, const JointLimit& limit) noexcept {
  return (swing - clamp_swing_to_cone(swing, limit)).norm();
}

double hinge_angle(const Vec3& direction, const Vec3& reference, const SwingBasis& basis) noexcept {
  return std::atan2(-direction.dot(basis.up), direction.dot(reference));
}

Vec3 project_hinge(const Vec3& direction, const Vec3& reference, const SwingBasis& basis,
                   double min_rad, double max_rad) noexcept {
  const double c = direction.dot(reference);
  const double s = -direction.dot(basis.up);
  const double h = std::sqrt(c * c + s * s);  // |c|, |s| <= 1: std::hypot's care not needed
  // A direction along the hinge axis has no in-plane part: take the straight pose (psi = 0).
  if (h < 1e-12) return hinge_direction(std::clamp(0.0, min_rad, max_rad), reference, basis);
  if (min_rad == 0.0 && max_rad == std::numbers::pi) {
    // The default range (the thesis's knee): psi in [0, pi] is s >= 0, no atan2; below it the
    // nearer bound is 0 unless the direction points against the reference (c < 0), else pi.
    if (s >= 0.0) return (c * reference - s * basis.up) / h;
    return c >= 0.0 ? reference : Vec3(-reference);
  }
  const double psi = std::atan2(s, c);
  // Inside the range the projection onto the hinge plane is the answer: no sin/cos round trip.
  if (psi >= min_rad && psi <= max_rad) return (c * reference - s * basis.up) / h;
  const auto wrapped_distance = [psi](double bound) {
    const double d = std::remainder(psi - bound, 2.0 * std::numbers::pi);
    return std::abs(d);
  };
  const double bound = wrapped_distance(min_rad) <= wrapped_distance(max_rad) ? min_rad : max_rad;
  return hinge_direction(bound, reference, basis);
}

HingeRange hinge_range(const JointLimit& limit) noexcept {
  if (!limit.active) return {0.0, std::numbers::pi};
  return {limit.hinge_min_deg * kDegToRad, limit.hinge_max_deg * kDegToRad};
}

Vec3 constrain_direction(const Chain& chain, std::size_t segment, const Vec3& direction,
                         const Vec3& reference, const Mat3& frame) noexcept {
  const JointLimit& limit = chain.limits[segment];
  if (chain.kinds[segment] == JointKind::Hinge) {
    const HingeRange range = hinge_range(limit);
    return project_hinge(direction, reference, swing_basis(reference, frame), range.min_rad,
                         range.max_rad);
  }
  if (!limit.active) return direction;
  const SwingBasis basis = swing_basis(reference, frame);
  const Vec2 swing = swing_of(direction, reference, basis);
  const Vec2 clamped = clamp_swing_to_cone(swing, limit);
  if (clamped == swing) return direction;
  return direction_from_swing(clamped, reference, basis);
}

bool has_constraints(const Chain& chain) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    if (chain.limits[i].active || chain.kinds[i] == JointKind::Hinge) return true;
  }
  return false;
}

bool on_limit(const Chain& chain, std::size_t segment, const Vec3& direction,
              const Vec3& reference, const Mat3& frame, double slack) noexcept {
  const JointLimit& limit = chain.limits[segment];
  const SwingBasis basis = swing_basis(reference, frame);
  if (chain.kinds[segment] == JointKind::Hinge) {
    const HingeRange range = hinge_range(limit);
    const double psi = hinge_angle(direction, reference, basis);
    return psi <= range.min_rad + slack || psi >= range.max_rad - slack;
  }
  if (!limit.active) return false;
  return cone_violation((1.0 + slack) * swing_of(direction, reference, basis), limit) > 0.0;
}

double constraint_violation(const Chain& chain, std::size_t segment, const Vec3& direction,
                            const Vec3& reference, const Mat3& frame) noexcept {
  const Vec3 constrained = constrain_direction(chain, segment, direction, reference, frame);
  return std::atan2(direction.cross(constrained).norm(), direction.dot(constrained));
}

}  // namespace legik

namespace legik {

Vec3 reverse_constrain_direction(const Chain& chain, std::size_t segment, const Vec3& direction,
                                 const Vec3& child, const Mat3& frame) noexcept {
  const std::size_t joint = segment + 1;
  const JointLimit& limit = chain.limits[joint];
  if (chain.kinds[joint] == JointKind::Hinge) {
    const HingeRange range = hinge_range(limit);
    return project_hinge(direction, child, swing_basis(child, frame), -range.max_rad,
                         -range.min_rad);
  }
  if (!limit.active) return direction;
  JointLimit mirrored = limit;
  mirrored.up_deg = limit.down_deg;
  mirrored.down_deg = limit.up_deg;
  mirrored.left_deg = limit.right_deg;
  mirrored.right_deg = limit.left_deg;
  const SwingBasis basis = swing_basis(child, frame);
  const Vec2 swing = swing_of(direction, child, basis);
  const Vec2 clamped = clamp_swing_to_cone(swing, mirrored);
  if (clamped == swing) return direction;
  return direction_from_swing(clamped, child, basis);
}

}  // namespace legik
