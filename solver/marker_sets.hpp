#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace legik {

//! Which leg: index into every per-leg array.
enum class LegSide { Left = 0, Right = 1 };
inline constexpr std::array<LegSide, 2> kLegSides{LegSide::Left, LegSide::Right};
[[nodiscard]] constexpr std::size_t leg_index(LegSide s) noexcept { return static_cast<std::size_t>(s); }
[[nodiscard]] constexpr std::string_view to_string(LegSide s) noexcept {
  return s == LegSide::Left ? "left" : "right";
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
  //! The segment-cluster model's rigid clusters ("A|B" synonyms; absent entries are dropped at
  //! resolution, at least 3 of each must remain). foot_cluster[0] is the chain's toe point and
  //! must be present.
  std::vector<std::string> thigh;
  std::vector<std::string> shank;
  std::vector<std::string> foot_cluster;
};

//! A marker-set preset or an explicit set. `pelvis` lists the pelvis cluster (e.g. LASI RASI LPSI
//! RPSI SACR); absent entries are dropped at resolution, at least 3 must remain for the tracked
//! model.
struct LegMarkerSet {
  std::string name;
  std::vector<std::string> pelvis;
  std::array<LegMarkerNames, 2> legs;
  //! The heel-less chain (hip -> knee -> ankle -> toe): chain[0] is the same side's ASIS, and
  //! the chain starts at the hip joint centre regressed from both ASIS and the pelvis's back
  //! markers (regression_hip_centre) instead of at a marker.
  bool hip_regression = false;
};

//! A marker protocol as data: one JSON file of config/marker_sets/ (format in its README.md).
//! Landmark patterns hold "{s}" where the side token goes ("{s}KNE" -> "LKNE" / "RKNE",
//! "GT{s}" -> "GTG" / "GTD"); a landmark lists synonyms, the first present in a recording wins.
struct MarkerProtocol {
  std::string name;
  std::string description;
  std::string source;  //!< file name (built in) or path (user file)
  int priority = 0;    //!< lower is tried first; ties by name
  std::array<std::string, 2> side;  //!< side token per LegSide
  std::vector<std::string> pelvis;  //!< literal labels, "A|B" for synonyms
  std::vector<std::pair<std::string, std::vector<std::string>>> landmarks;  //!< in file order
  std::vector<std::string> chain;  //!< landmark names root -> tip (4, or 5 with a root)
  std::vector<std::string> foot;   //!< landmark names of the rigid foot cluster (tracked model)
  std::string knee;                //!< landmark name of the tracked model's knee marker
  //! Segment clusters (cluster model): label patterns with "{s}", "A|B" synonyms; the foot
  //! cluster's first entry is the toe point. Empty when the protocol has none.
  std::vector<std::string> thigh_cluster;
  std::vector<std::string> shank_cluster;
  std::vector<std::string> foot_cluster;
};

//! Parses one protocol file's text; throws std::invalid_argument naming `source` and the problem.
[[nodiscard]] MarkerProtocol parse_marker_protocol(std::string_view json_text, std::string_view source);
//! Reads and parses a user protocol file; throws std::invalid_argument.
[[nodiscard]] MarkerProtocol load_marker_protocol_file(const std::string& path);
//! The protocols compiled in from config/marker_sets/*.json, in detection order (priority).
[[nodiscard]] const std::vector<MarkerProtocol>& marker_protocols();
//! The labels of one side of a protocol: every synonym with the side token put in, joined by '|'.
[[nodiscard]] std::string landmark_labels(const MarkerProtocol& p, std::string_view landmark, LegSide side);
//! The protocol as a marker set (chain/foot/knee entries are "A|B" synonym lists).
[[nodiscard]] LegMarkerSet to_marker_set(const MarkerProtocol& p);
//! The protocol's heel-less chain "NAME-no-heel": hip (regressed from the ASIS) -> knee -> ankle
//! (ankle_lateral, else ankle_joint) -> toe, roles "hip", "knee", "ankle", "toe"; no foot cluster.
//! nullopt when the protocol's chain does not start at the ASIS or it names no ankle marker.
[[nodiscard]] std::optional<LegMarkerSet> to_no_heel_set(const MarkerProtocol& p);

//! The built-in presets in auto-detection order: one per protocol ("plug-in-gait", "optitrack",
//! "rizzoli", "rizzoli-asis", "rizzoli-psis", "codamotion", "opensim", then the added protocols),
//! then the heel-less chain of every protocol whose chain starts at the ASIS and that names an
//! ankle marker ("plug-in-gait-no-heel", ...; to_no_heel_set), so a chain with a heel always wins.
[[nodiscard]] const std::vector<LegMarkerSet>& marker_set_presets();
//! The preset with this name, or the user protocol file when `name` ends in ".json" (loaded once);
//! throws std::invalid_argument listing the valid names.
[[nodiscard]] const LegMarkerSet& marker_set_preset(std::string_view name);

//! How one protocol fits a recording's labels (computed once per recording, at setup).
struct ProtocolMatch {
  const MarkerProtocol* protocol = nullptr;
  //! Per side: landmark -> matched recording label ("" when absent), in the protocol's order.
  std::array<std::vector<std::pair<std::string, std::string>>, 2> landmarks;
  std::vector<std::string> missing_chain;    //!< "left heel (LHEE)" ... for the thesis chain
  std::vector<std::string> missing_tracked;  //!< the same for the tracked model
  //! The same for the heel-less chain (to_no_heel_set); one entry saying why when the protocol
  //! has none.
  std::vector<std::string> missing_no_heel;
  //! The same for the segment-cluster model (pelvis, thigh, shank and foot clusters of 3+).
  std::vector<std::string> missing_cluster;
  std::size_t chain_found = 0;               //!< chain landmarks found, both sides
  std::size_t landmarks_found = 0;           //!< all landmarks found, both sides
};
[[nodiscard]] ProtocolMatch match_protocol(const MarkerProtocol& p, std::span<const std::string> labels);
//! Every protocol scored against `labels`, best first: complete chains first (in protocol order,
//! so the pick equals the first-fit one), then complete heel-less chains (in protocol order), then
//! by chain landmarks found, then landmarks found.
[[nodiscard]] std::vector<ProtocolMatch> match_protocols(std::span<const std::string> labels);
//! How many times the matcher ran in this process (tests: once per recording, never per frame).
[[nodiscard]] std::size_t protocol_match_runs() noexcept;

//! An explicit set from two chain specs (labels or 0-based indices separated by ';' or ',', e.g.
//! "LASI;LKNE;LHEE;LTOE" or "19;24;27;28"). Roles: last = "toe", first = "origin"; with 4+
//! entries the two before the toe are "knee" and "heel", with 5 the first is "root".
//! No foot cluster, no pelvis cluster (thesis model only). Throws std::invalid_argument naming
//! the bad spec.
[[nodiscard]] LegMarkerSet explicit_marker_set(std::string_view left_spec, std::string_view right_spec);

//! Label comparison key: the text after the last ':' (subject prefix), lowercased, with '.',
//! '_', '-' and ' ' removed ("Subject:L.ASIS" -> "lasis").
[[nodiscard]] std::string normalize_label(std::string_view label);

//! Which parts of a marker set a model needs.
enum class MarkerNeeds {
  Chain,    ///< the thesis chain of both legs
  Tracked,  ///< pelvis cluster (>= 3), foot cluster and knee marker of both legs
  Cluster,  ///< pelvis, thigh, shank and foot clusters (>= 3 each, the toe present) of both legs
};

//! What the labels show when the asked-for model cannot run on them, for the no-match error:
//! "thigh and shank marker clusters ... but no knee marker" (CAST R_THIGH_1..4 / R_SHANK_1..4,
//! OpenSim R.Thigh.Upper, Motive Skeleton_LThigh1 / Skeleton_LShin2) and which cluster protocol
//! solves them with the segment-cluster model (or that none names them), or "no markers below
//! the pelvis"; empty when neither applies.
[[nodiscard]] std::string unsupported_labels_note(std::span<const std::string> labels);

struct DetectedMarkerSet {
  LegMarkerSet set;
  std::string reason;  //!< human-readable: which preset and why (for the CLI and logs)
};

//! Picks the first preset whose needed labels all occur in `labels` (case-, prefix- and
//! punctuation-insensitive); the returned set has the synonyms found in place of "A|B" lists.
//! Throws std::invalid_argument when none fits: the landmarks found per side, the closest
//! protocol and what it lacks, a ready --joints-left/--joints-right line of best guesses, and
//! per preset the first missing label.
[[nodiscard]] DetectedMarkerSet detect_marker_set(std::span<const std::string> labels,
                                                  MarkerNeeds needs);

inline constexpr std::size_t kNoMarker = std::numeric_limits<std::size_t>::max();

//! A leg's labels resolved to point indices of one trial / stream (done once, at setup).
struct ResolvedLeg {
  std::vector<std::size_t> chain;
  std::vector<std::size_t> foot;  //!< empty when the set has no foot cluster
  std::size_t knee = kNoMarker;
  std::vector<std::size_t> thigh;         //!< only the labels found (cluster model)
  std::vector<std::size_t> shank;
  std::vector<std::size_t> foot_cluster;  //!< [0] is the toe point
};
struct ResolvedMarkerSet {
  std::vector<std::size_t> pelvis;  //!< only the labels that were found
  std::array<ResolvedLeg, 2> legs;
};

//! Index of `label` in `labels`: exact match first, then by normalize_label; a decimal number is
//! taken as a 0-based index; "A|B|C" tries each synonym in turn. kNoMarker when absent (or out of
//! range).
[[nodiscard]] std::size_t find_label(std::span<const std::string> labels, std::string_view label);

//! Resolves what `needs` requires; throws std::invalid_argument naming the set, the leg and the
//! missing label (or the out-of-range index).
[[nodiscard]] ResolvedMarkerSet resolve_marker_set(const LegMarkerSet& set,
                                                   std::span<const std::string> labels,
                                                   MarkerNeeds needs);

}  // namespace legik
