#pragma once

#include <string_view>

namespace legik {

//! Outcome of one per-frame solve (KDL convention: usable, usable-but-poor, unusable).
enum class SolveStatus {
  Converged,     ///< residual within tolerance
  Degraded,      ///< unreachable target, iteration cap or stall: the pose is usable, lengths exact
  InvalidInput,  ///< missing or non-finite inputs: no pose was produced
};

[[nodiscard]] constexpr std::string_view to_string(SolveStatus s) noexcept {
  switch (s) {
    case SolveStatus::Converged: return "converged";
    case SolveStatus::Degraded: return "degraded";
    case SolveStatus::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

}  // namespace legik
