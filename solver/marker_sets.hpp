#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace legik {

//! Which leg: index into every per-leg array.
enum class Side { Left = 0, Right = 1 };
inline constexpr std::array<Side, 2> kSides{Side::Left, Side::Right};
[[nodiscard]] constexpr std::size_t index(Side s) noexcept { return static_cast<std::size_t>(s); }
[[nodiscard]] constexpr std::string_view to_string(Side s) noexcept {
  return s == Side::Left ? "left" : "right";
}

//! The labels one leg uses. `chain` runs root -> tip (the thesis chain: origin, knee, heel, toe
//! tip, optionally with a pelvis root before the origin); `roles` names each chain entry
//! ("root", "origin", "knee", "heel", "toe"). `foot` is the rigid foot cluster (heel, toe,
//! ankle) and `knee` the knee marker of the tracked model. A label may be a 0-based point index
//! written in decimal (explicit chains).
struct LegMarkerNames {
  std::vector<std::string> chain;
  std::vector<std::string> roles;
  std::vector<std::string> foot;
  std::string knee;
};

//! A marker-set preset or an explicit set. `pelvis` lists the pelvis cluster (e.g. LASI RASI LPSI
//! RPSI SACR); absent entries are dropped at resolution, at least 3 must remain for the tracked
//! model.
struct MarkerSet {
  std::string name;
  std::vector<std::string> pelvis;
  std::array<LegMarkerNames, 2> legs;
};

//! The built-in presets, in auto-detection order: "plug-in-gait", "optitrack", "rizzoli",
//! "rizzoli-asis", "rizzoli-psis", "codamotion", "opensim".
[[nodiscard]] const std::vector<MarkerSet>& marker_set_presets();
//! The preset with this name; throws std::invalid_argument listing the valid names.
[[nodiscard]] const MarkerSet& marker_set_preset(std::string_view name);

//! An explicit set from two chain specs (labels or 0-based indices separated by ';' or ',', e.g.
//! "LASI;LKNE;LHEE;LTOE" or "19;24;27;28"). Roles: last = "toe", first = "origin"; with 4+
//! entries the two before the toe are "knee" and "heel", with 5 the first is "root".
//! No foot cluster, no pelvis cluster (thesis model only). Throws std::invalid_argument naming
//! the bad spec.
[[nodiscard]] MarkerSet explicit_marker_set(std::string_view left_spec, std::string_view right_spec);

//! Label comparison key: the text after the last ':' (subject prefix), lowercased, with '.',
//! '_', '-' and ' ' removed ("Subject:L.ASIS" -> "lasis").
[[nodiscard]] std::string normalize_label(std::string_view label);

//! Which parts of a marker set a model needs.
enum class MarkerNeeds {
  Chain,    ///< the thesis chain of both legs
  Tracked,  ///< pelvis cluster (>= 3), foot cluster and knee marker of both legs
};

struct DetectedMarkerSet {
  MarkerSet set;
  std::string reason;  //!< human-readable: which preset and why (for the CLI and logs)
};

//! Picks the first preset whose needed labels all occur in `labels` (case-, prefix- and
//! punctuation-insensitive). Throws std::invalid_argument listing, per preset, the first missing
//! label, when none fits.
[[nodiscard]] DetectedMarkerSet detect_marker_set(std::span<const std::string> labels,
                                                  MarkerNeeds needs);

inline constexpr std::size_t kNoMarker = std::numeric_limits<std::size_t>::max();

//! A leg's labels resolved to point indices of one trial / stream (done once, at setup).
struct ResolvedLeg {
  std::vector<std::size_t> chain;
  std::vector<std::size_t> foot;  //!< empty when the set has no foot cluster
  std::size_t knee = kNoMarker;
};
struct ResolvedMarkerSet {
  std::vector<std::size_t> pelvis;  //!< only the labels that were found
  std::array<ResolvedLeg, 2> legs;
};

//! Index of `label` in `labels`: exact match first, then by normalize_label; a decimal number is
//! taken as a 0-based index. kNoMarker when absent (or out of range).
[[nodiscard]] std::size_t find_label(std::span<const std::string> labels, std::string_view label);

//! Resolves what `needs` requires; throws std::invalid_argument naming the set, the leg and the
//! missing label (or the out-of-range index).
[[nodiscard]] ResolvedMarkerSet resolve_marker_set(const MarkerSet& set,
                                                   std::span<const std::string> labels,
                                                   MarkerNeeds needs);

}  // namespace legik
