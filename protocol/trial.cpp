#include "protocol/trial.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <utility>

namespace legik {

std::optional<std::size_t> Trial::find(std::string_view label) const noexcept {
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] == label) return i;
  }
  return std::nullopt;
}

std::optional<double> metres_per_unit(std::string_view units) noexcept {
  // Trim spaces and NULs: C3D strings are space-padded, some writers pad with NUL.
  while (!units.empty() && (units.back() == ' ' || units.back() == '\0')) units.remove_suffix(1);
  while (!units.empty() && units.front() == ' ') units.remove_prefix(1);
  std::string lower;
  for (char c : units) lower.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  static constexpr std::array<std::pair<std::string_view, double>, 9> kUnits{{
      {"mm", 1e-3},
      {"millimeters", 1e-3},
      {"millimetres", 1e-3},
      {"cm", 1e-2},
      {"m", 1.0},
      {"meters", 1.0},
      {"metres", 1.0},
      {"in", 0.0254},
      {"inches", 0.0254},
  }};
  for (const auto& [name, factor] : kUnits) {
    if (lower == name) return factor;
  }
  return std::nullopt;
}

}  // namespace legik
