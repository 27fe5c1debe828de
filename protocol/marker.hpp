#pragma once

#include <cmath>
#include <limits>

namespace legik {

//! One marker position in metres, in the source's world frame. NaN coordinates mean "not seen".
struct Marker {
  double x = std::numeric_limits<double>::quiet_NaN();
  double y = std::numeric_limits<double>::quiet_NaN();
  double z = std::numeric_limits<double>::quiet_NaN();

  [[nodiscard]] bool valid() const noexcept {
    return !(std::isnan(x) || std::isnan(y) || std::isnan(z));
  }
  [[nodiscard]] static Marker missing() noexcept { return {}; }
};

}  // namespace legik
