#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/trial.hpp"
#include "solver/chain.hpp"
#include "solver/leg_result.hpp"
#include "solver/marker_sets.hpp"
#include "solver/pose_prior.hpp"
#include "solver/solver.hpp"

namespace legik {

//! What is an input and what is solved.
enum class LegModelKind {
  Thesis,   ///< chain origin + toe tip in; knee and heel solved and compared with their markers
  Tracked,  ///< pelvis and foot rigid bodies in; hip/ankle centres from offsets; knee solved
  Cluster,  ///< pelvis, thigh, shank and foot clusters in; functional joint centres; no knee marker
};
//! Variants of the thesis model.
enum class ThesisVariant {
  Unconstrained,  ///< each chain from its own waist marker, cold start from the calibration pose
  Sacrum,         ///< both chains start at the midpoint of the two waist markers
  Constrained,    ///< per-joint four-angle limits (thesis Table 2 or given)
  Prior,          ///< seeded every frame from the subject's pose prior
};
//! Where the tracked model takes the knee's bend direction from.
//! Foot / Pelvis: a flexion-dependent angle law against that body; Both: their sum; Regression:
//! an affine map of the foot's orientation and the hip-ankle direction in the pelvis frame; All:
//! Regression (weighted by the length of its estimate) plus Both (the default, measured best in
//! docs/accuracy.md).
enum class PoleSource { Foot, Pelvis, Both, Regression, All };
//! What the tracked model's shank ends at.
enum class AnkleSource {
  Marker,  ///< the ankle (lateral malleolus) marker: rigid with the shank, like the knee marker
  Fit,     ///< the centre of the knee marker's sphere in the foot frame (functional ankle centre)
};

[[nodiscard]] LegModelKind parse_leg_model(std::string_view name);     //!< "thesis" | "tracked" | "cluster"
[[nodiscard]] ThesisVariant parse_thesis_variant(std::string_view name);
[[nodiscard]] PoleSource parse_pole_source(std::string_view name);     //!< "foot"|"pelvis"|"both"|"regression"|"all"
[[nodiscard]] std::string_view to_string(LegModelKind k) noexcept;
[[nodiscard]] std::string_view to_string(ThesisVariant v) noexcept;
[[nodiscard]] std::string_view to_string(PoleSource p) noexcept;
[[nodiscard]] const std::vector<std::string_view>& thesis_variant_names();

//! The thesis's Table 2 (b) limits for a 4-marker chain (up, down, left, right in degrees):
//! origin 10/10/10/10, knee 30/30/1/1, heel 10/10/10/10, toe 0 (5-marker chains: Table 2 (a)).
[[nodiscard]] std::vector<JointLimit> thesis_table2_limits(std::size_t joint_count);

//! Parses the thesis CLI's limit syntax (Appendix A): "<joint>->[up,down,left,right];..." with
//! 0-based joint ids, e.g. "1->[30,30,1,1];2->[10,10,10,10]". Joints not named stay unlimited.
//! Throws std::invalid_argument naming the offending entry (syntax, joint out of range, angle
//! outside [0, 180]).
[[nodiscard]] std::vector<JointLimit> parse_joint_limits(std::string_view spec,
                                                         std::size_t joint_count);

//! Which frames calibrate the model. Auto: the first `fraction` of the trial's frames in which
//! every marker the model uses is visible, at most `max_seconds`.
struct CalibrationWindow {
  enum class Mode { Auto, Frames, Seconds, WholeTrial };
  Mode mode = Mode::Auto;
  double fraction = 0.4;
  double max_seconds = 10.0;
  std::size_t frames = 0;  //!< Mode::Frames: this many fully visible frames
  double seconds = 0.0;    //!< Mode::Seconds: the fully visible frames within the first `seconds`
};

struct TrackedOptions {
  PoleSource pole = PoleSource::All;
  AnkleSource ankle = AnkleSource::Fit;
  //! Metres from the knee marker to the knee joint centre along the knee axis (medial). Used
  //! only for the reported knee centre; the compared knee marker does not depend on it.
  double knee_marker_offset = 0.0;
  //! A leg that hardly moved in the calibration window (flexion range under a quarter of the
  //! other leg's) fits its bend and knee-marker offset laws to the other leg's window samples
  //! too, reflected about the pelvis's sagittal plane (as the pose prior does for every leg).
  bool mirror_static_leg = true;
  //! After the affine bend and offset regressions, a Gaussian-kernel ridge regression of their
  //! window residuals (bend angle about the hip-ankle line, the two offsets) on the pelvis-frame
  //! hip-ankle direction and the flexion measure corrects the pole and the knee marker
  //! (docs/accuracy.md, "Tracked model (session 10)").
  bool residual_kernel = true;
  //! The ankle taken as a hinge in the foot frame (the knee marker near a plane of the foot
  //! body, tilted with the hip's position over the foot) gives a geometric bend direction that is
  //! blended into the learned one (docs/accuracy.md, "Tracked model (session 12)").
  bool ankle_hinge = true;
  //! Near full extension (the knee close to the hip-ankle line, its bend angle ill-defined) the
  //! knee marker is blended toward an estimate that does not depend on that angle: its offset from
  //! the ankle centre in the foot frame, an affine map of the hip's (docs/accuracy.md, "Tracked
  //! model (session 13)", "Round 3 (near full extension)").
  bool extension_blend = true;
};

//! When the cluster model trusts SCoRE over its fallback, by FunctionalJoint::excitation_ball
//! (about the rms spread in radians of the relative rotation about the least-moved direction).
struct ClusterOptions {
  //! Hip: below this the regression hip (Bell et al. 1990). 0.15 rad (~9 degrees): a walking
  //! window's 0.05-0.09 gave SCoRE centres farther from the truth (synthetic) and from pyCGM2's
  //! than the regression (docs/accuracy.md, "Segment-cluster model"); functional hip calibrations
  //! move the hip through much larger star-arc motions (Camomilla et al. 2006, J Biomech 39:1096).
  double hip_min_excitation = 0.15;
  //! Ankle: below this the ankle is a hinge (SARA axis, placed on the knee's plane). 0.05: the
  //! synthetic ankle (a pure hinge) has 0.027, the shared walking trials 0.06-0.10.
  double ankle_min_excitation = 0.05;
};

struct LegModelConfig {
  LegModelKind model = LegModelKind::Thesis;
  ThesisVariant variant = ThesisVariant::Unconstrained;
  std::string algorithm = "fabrik";   //!< any name make_solver() accepts
  SolverOptions solver{};
  std::string marker_set = "auto";    //!< a preset name or "auto"; ignored with explicit_set
  std::optional<LegMarkerSet> explicit_set;
  //! Constrained variant: per leg, one limit per chain joint; empty = thesis_table2_limits().
  std::array<std::vector<JointLimit>, 2> limits;
  PosePriorOptions prior{};
  //! The thesis prior variant on the heel-less chain (LegMarkerSet::hip_regression sets) uses
  //! these instead of `prior`: its own defaults (heel_less_prior_defaults), as the heel chain's
  //! were chosen on trials with heel markers (docs/accuracy.md, "Thesis prior (session 13)").
  PosePriorOptions heel_less_prior = heel_less_prior_defaults();
  TrackedOptions tracked{};
  ClusterOptions cluster{};
};

//! What calibration used.
struct CalibrationSummary {
  std::string source;             //!< the trial calibrated from
  std::size_t window_end = 0;     //!< first frame after the window (of the calibration trial)
  std::size_t frames_used = 0;    //!< fully visible frames the window contained
  std::size_t prior_samples = 0;  //!< pose-prior samples kept (0 without a prior)
  //! How the joint centres no marker marks were placed, e.g. "left hip: SCoRE (...)", or where
  //! the thesis prior's chain starts; empty for the plain thesis variants and the tracked model.
  std::string note;
};

class LegModelImpl;

//! A two-leg tracker: built once from a config and the stream's labels (labels are resolved to
//! indices here), calibrated once, then solve() per frame. Not thread-safe; one per stream.
class LegTracker {
 public:
  //! Throws std::invalid_argument naming the bad option, the unknown algorithm or the label
  //! that is missing.
  LegTracker(const LegModelConfig& config, std::span<const std::string> labels);
  ~LegTracker();
  LegTracker(LegTracker&&) noexcept;
  LegTracker& operator=(LegTracker&&) noexcept;

  //! Which marker set is used and why (auto-detection says which preset it picked).
  [[nodiscard]] const std::string& marker_set_description() const noexcept;
  [[nodiscard]] const LegMarkerSet& marker_set() const noexcept;
  [[nodiscard]] const LegModelConfig& config() const noexcept;

  //! Calibrates lengths, offsets and the pose prior from `trial` (this stream's recording or a
  //! separate calibration trial; its labels are resolved on their own). Throws
  //! std::invalid_argument when the window holds too few fully visible frames.
  CalibrationSummary calibrate(const Trial& trial, const CalibrationWindow& window = {});
  [[nodiscard]] bool calibrated() const noexcept;
  //! The points of a trial with these labels that must all be visible in a calibration frame.
  [[nodiscard]] std::vector<std::size_t> calibration_markers(std::span<const std::string> labels) const;
  //! The per-leg output layout; segment lengths are valid after calibrate().
  [[nodiscard]] const std::array<LegLayout, 2>& layouts() const noexcept;

  //! Solves one frame (the markers of the stream, indexed as the labels given at construction).
  //! Never throws, never allocates. Before calibration every leg is InvalidInput.
  void solve(std::span<const Marker> frame, FrameResult& out) noexcept;
  //! Forgets per-frame state (warm starts, velocities), e.g. after a seek or a gap.
  void reset() noexcept;
  //! Keeps a copy of that per-frame state, which restore_state() puts back: solve() calls
  //! between the two leave no trace (a dry run that brings the solve's code and data into the
  //! caches before a frame is due; server/pipeline.hpp, prewarm). Never allocates.
  void save_state() noexcept;
  void restore_state() noexcept;

 private:
  std::unique_ptr<LegModelImpl> impl_;
};

//! The frames of `trial` that calibrate: indices of fully visible frames (every index in
//! `markers` finite) inside `window`, and the first frame after the window. Throws
//! std::invalid_argument when fewer than `min_frames` remain.
struct WindowFrames {
  std::vector<std::size_t> frames;
  std::size_t end = 0;
};
[[nodiscard]] WindowFrames select_calibration_frames(const Trial& trial,
                                                     std::span<const std::size_t> markers,
                                                     const CalibrationWindow& window,
                                                     std::size_t min_frames = 10);

}  // namespace legik
