#pragma once

#include <cstdint>
#include <random>

#include "solver/chain.hpp"
#include "solver/types.hpp"

namespace legik::test {

//! An active four-angle cone limit (degrees).
[[nodiscard]] JointLimit cone(double up, double down, double left, double right);

//! The thesis-like chain waist -> knee -> heel -> toe (thesis lengths 0.54 / 0.477 / 0.241 m).
//! Constrained: hip cone (up 100, down 30, left 40, right 30), hinge knee 0..150, ankle cone
//! (up 130, down 20, left 35, right 25); the foot points forward at swing up ~90 degrees.
[[nodiscard]] Chain thesis_chain(bool constrained);
//! hip -> knee -> ankle, 0.43 / 0.42 m; constrained: the same hip cone and hinge knee.
[[nodiscard]] Chain hip_knee_ankle_chain(bool constrained);

//! Random swings: uniform directions when the joint is unconstrained, uniform inside the cone
//! (or hinge range) otherwise.
[[nodiscard]] JointArray<Vec2> random_swings(const Chain& chain, std::mt19937_64& rng);
//! A rotation about the frame's up axis (pelvis yaw) by a uniform angle.
[[nodiscard]] Mat3 random_yaw(std::mt19937_64& rng);

//! LEGIK_PROPERTY_COUNT from the environment, else `fallback`.
[[nodiscard]] int property_count(int fallback);

}  // namespace legik::test
