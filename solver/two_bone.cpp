#include "solver/two_bone.hpp"

#include <algorithm>
#include <cmath>

namespace legik {

namespace {

constexpr double kTiny = 1e-12;
constexpr double kCollinearSin = 1e-6;

//! Flexion of the knee when it sits at circle direction w, for a hinge at joint 1.
double hinge_flexion(const KneeCircle& c, const Vec3& w, double l0, const Mat3& frame) noexcept {
  const Vec3 thigh = (c.along * c.axis + c.radius * w) / l0;
  const Vec3 shank = ((c.distance - c.along) * c.axis - c.radius * w).normalized();
  return hinge_angle(shank, thigh, swing_basis(thigh, frame));
}

}  // namespace

bool perpendicular_unit(const Vec3& candidate, const Vec3& axis, Vec3& out) noexcept {
  const Vec3 w = candidate - candidate.dot(axis) * axis;
  const double n = w.norm();
  if (!std::isfinite(n) || n <= kCollinearSin * candidate.norm() || n < kTiny) return false;
  out = w / n;
  return true;
}

KneeCircle knee_circle(const Vec3& root, const Vec3& sub, double l0, double l1,
                       const Vec3& fallback_axis) noexcept {
  const Vec3 v = sub - root;
  const double raw = v.norm();
  const Vec3 axis = raw > kTiny ? Vec3(v / raw) : fallback_axis;
  const double d = std::clamp(raw, std::abs(l0 - l1), l0 + l1);
  if (d < kTiny) return {axis, 0.0, l0, d};  // equal bones folded onto the root
  const double along = (d * d + l0 * l0 - l1 * l1) / (2.0 * d);
  return {axis, along, std::sqrt(std::max(0.0, l0 * l0 - along * along)), d};
}

bool hinge_bend(const KneeCircle& c, double l0, double l1, const Mat3& frame,
                const HingeRange& range, Vec3& out) noexcept {
  const Vec3 lateral = frame.col(0);
  Vec3 lat_perp;
  if (c.radius < kTiny || !perpendicular_unit(lateral, c.axis, lat_perp)) return false;
  const double m = (lateral - lateral.dot(c.axis) * c.axis).norm();
  const double cos_knee = (c.along * (c.distance - c.along) - c.radius * c.radius) / (l0 * l1);
  const double a = lateral.dot(c.axis) * ((c.distance - c.along) / l1 - cos_knee * c.along / l0);
  const double b = c.radius * (1.0 / l1 + cos_knee / l0);
  if (std::abs(b) < kTiny || std::abs(a / b) > m) return false;
  const double k = a / (b * m);
  const Vec3 side = c.axis.cross(lat_perp);
  const double s = std::sqrt(std::max(0.0, 1.0 - k * k));
  const Vec3 w1 = k * lat_perp + s * side;
  const Vec3 w2 = k * lat_perp - s * side;
  const auto outside = [&](const Vec3& w) {
    const double psi = hinge_flexion(c, w, l0, frame);
    return std::max({0.0, range.min_rad - psi, psi - range.max_rad});
  };
  out = outside(w1) <= outside(w2) ? w1 : w2;
  return true;
}

}  // namespace legik
