#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "protocol/marker.hpp"

namespace legik {

//! Positions in metres, angles in radians, in the trial's world frame unless a name says otherwise.
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

//! Upper bound on joints per chain (root + up to 7 more); all per-chain storage is fixed-size.
inline constexpr std::size_t kMaxChainJoints = 8;

template <typename T>
using JointArray = std::array<T, kMaxChainJoints>;

[[nodiscard]] inline Vec3 to_vec(const Marker& m) noexcept { return {m.x, m.y, m.z}; }
[[nodiscard]] inline Marker to_marker(const Vec3& v) noexcept { return {v.x(), v.y(), v.z()}; }
[[nodiscard]] inline bool all_finite(const Vec3& v) noexcept { return v.allFinite(); }

}  // namespace legik
