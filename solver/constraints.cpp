#include "solver/constraints.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace legik {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kParallelSin = 1e-6;  // |sin| below which two unit directions count as parallel
constexpr int kMaxBisection = 96;

//! Root of the ellipse-distance equation by bisection (distance from a point outside an ellipse
//! with semi-axes e0 >= e1 > 0 to the ellipse, first quadrant; the classic parametrisation by t).
double ellipse_root(double r0, double z0, double z1, double g) noexcept {
  const double n0 = r0 * z0;
  double s0 = z1 - 1.0;
  double s1 = g < 0.0 ? 0.0 : std::hypot(n0, z1) - 1.0;
  double s = 0.0;
  for (int i = 0; i < kMaxBisection; ++i) {
    s = 0.5 * (s0 + s1);
    if (s == s0 || s == s1) break;
    const double a = n0 / (s + r0);
    const double b = z1 / (s + 1.0);
    const double v = a * a + b * b - 1.0;
    if (v > 0.0) {
      s0 = s;
    } else if (v < 0.0) {
      s1 = s;
    } else {
      break;
    }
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
      const double g = z0 * z0 + z1 * z1 - 1.0;
      const double r0 = (e0 / e1) * (e0 / e1);
      const double s = ellipse_root(r0, z0, z1, g);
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
  const double s = std::hypot(x, y);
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
  // A direction along the hinge axis has no in-plane part: take the straight pose (psi = 0).
  double psi = std::hypot(c, s) < 1e-12 ? 0.0 : std::atan2(s, c);
  if (psi < min_rad || psi > max_rad) {
    const auto wrapped_distance = [psi](double bound) {
      const double d = std::remainder(psi - bound, 2.0 * std::numbers::pi);
      return std::abs(d);
    };
    psi = wrapped_distance(min_rad) <= wrapped_distance(max_rad) ? min_rad : max_rad;
  }
  return hinge_direction(psi, reference, basis);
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

double constraint_violation(const Chain& chain, std::size_t segment, const Vec3& direction,
                            const Vec3& reference, const Mat3& frame) noexcept {
  const Vec3 constrained = constrain_direction(chain, segment, direction, reference, frame);
  return std::atan2(direction.cross(constrained).norm(), direction.dot(constrained));
}

}  // namespace legik
