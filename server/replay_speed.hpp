#pragma once

// The replay speed as the config, the command line and the protocol write it: a factor in
// (0, 100], or "max" (kMaxSpeed: as fast as the pipeline takes frames, none skipped;
// replay_source.hpp).

#include <charconv>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

#include <nlohmann/json.hpp>

namespace legik::server {

inline constexpr double kMaxSpeed = std::numeric_limits<double>::infinity();
inline constexpr double kMinSpeedFactor = 0.01;
inline constexpr double kMaxSpeedFactor = 100.0;

[[nodiscard]] inline bool is_max_speed(double speed) noexcept { return speed == kMaxSpeed; }

//! A factor in (0, 100] or kMaxSpeed.
[[nodiscard]] inline bool valid_speed(double speed) noexcept {
  return (speed > 0.0 && speed <= kMaxSpeedFactor) || is_max_speed(speed);
}

//! "max" -> kMaxSpeed, else a number in (0, 100]; std::invalid_argument naming `what` otherwise.
[[nodiscard]] inline double parse_speed(std::string_view text, std::string_view what) {
  if (text == "max") return kMaxSpeed;
  double speed = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, speed);
  if (ec != std::errc{} || ptr != end || !(speed > 0.0 && speed <= kMaxSpeedFactor)) {
    throw std::invalid_argument(std::string(what) + ": speed must be a number in (0, 100] or max, got '" +
                                std::string(text) + "'");
  }
  return speed;
}

//! A number, or "max".
[[nodiscard]] inline nlohmann::json speed_json(double speed) {
  if (is_max_speed(speed)) return "max";
  return speed;
}

}  // namespace legik::server
