#include "solver/leg_model.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "solver/synthetic_trial.hpp"
#include "solver/trial_runner.hpp"
#include "tests/solver/alloc_counter.hpp"

namespace legik {
namespace {

const Trial& synthetic_walk() {
  static const Trial trial = [] {
    SynthOptions o;
    o.seconds = 6.0;
    o.noise_mm = 1.0;
    return make_synthetic_trial(o);
  }();
  return trial;
}

LegModelConfig thesis(ThesisVariant v, std::string algorithm = "fabrik") {
  LegModelConfig c;
  c.variant = v;
  c.algorithm = std::move(algorithm);
  return c;
}

LegModelConfig tracked(std::string algorithm = "fabrik") {
  LegModelConfig c;
  c.model = LegModelKind::Tracked;
  c.algorithm = std::move(algorithm);
  c.tracked.knee_marker_offset = 0.05;  // the synthetic knee marker sits 5 cm lateral of the KJC
  return c;
}

//! Mean distance (after the window) between a solved joint of `leg` and a true joint centre.
double mean_joint_error(const TrialRun& run, const Trial& trial, std::size_t leg,
                        std::size_t joint, const std::string& truth, bool point = false) {
  const std::size_t t = *trial.find(truth);
  double sum = 0.0;
  int n = 0;
  for (std::size_t f = run.metrics.first_evaluated_frame; f < trial.frame_count; ++f) {
    const LegResult& r = run.frames[f].legs[leg];
    if (r.status == SolveStatus::InvalidInput) continue;
    const Vec3 est = point ? r.estimated[joint] : r.joints[joint];
    sum += (est - to_vec(trial.frame(f)[t])).norm();
    ++n;
  }
  return n > 0 ? sum / n : INFINITY;
}

TEST(LegModel, AutoDetectsTheSyntheticPluginGaitSet) {
  const LegTracker tracker(thesis(ThesisVariant::Unconstrained), synthetic_walk().labels);
  EXPECT_EQ(tracker.marker_set().name, "plug-in-gait");
  EXPECT_NE(tracker.marker_set_description().find("LASI->LKNE->LHEE->LTOE"), std::string::npos);
}

TEST(LegModel, CalibrationWindowDefaultsTo40PercentOfVisibleFrames) {
  const Trial& trial = synthetic_walk();
  TrialRun run = run_trial(trial, thesis(ThesisVariant::Unconstrained));
  EXPECT_EQ(run.calibration.frames_used, 240u);  // 40 % of 600 fully visible frames
  EXPECT_EQ(run.metrics.first_evaluated_frame, 240u);
  EXPECT_EQ(run.metrics.frames_evaluated, 360u);
  TrialRunOptions frames;
  frames.window.mode = CalibrationWindow::Mode::Frames;
  frames.window.frames = 50;
  EXPECT_EQ(run_trial(trial, thesis(ThesisVariant::Unconstrained), frames).metrics.frames_evaluated,
            550u);
  TrialRunOptions seconds;
  seconds.window.mode = CalibrationWindow::Mode::Seconds;
  seconds.window.seconds = 1.5;
  EXPECT_EQ(run_trial(trial, thesis(ThesisVariant::Unconstrained), seconds).metrics.first_evaluated_frame,
            150u);
  TrialRunOptions separate;
  separate.calibration_trial = &trial;
  EXPECT_EQ(run_trial(trial, thesis(ThesisVariant::Prior), separate).metrics.frames_evaluated, 600u);
  TrialRunOptions tiny;
  tiny.window.mode = CalibrationWindow::Mode::Frames;
  tiny.window.frames = 3;
  EXPECT_THROW((void)run_trial(trial, thesis(ThesisVariant::Unconstrained), tiny),
               std::invalid_argument);
}

TEST(LegModel, ThesisVariantsKeepSegmentLengthsExactly) {
  for (std::string_view v : thesis_variant_names()) {
    const TrialRun run = run_trial(synthetic_walk(), thesis(parse_thesis_variant(v)));
    EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4) << v;
    EXPECT_EQ(run.metrics.legs_invalid, 0u) << v;
  }
}

TEST(LegModel, PriorBeatsThePlainThesisOnSyntheticGait) {
  const TrialRun plain = run_trial(synthetic_walk(), thesis(ThesisVariant::Unconstrained));
  const TrialRun prior = run_trial(synthetic_walk(), thesis(ThesisVariant::Prior));
  EXPECT_LE(prior.metrics.mean_error("knee"), 0.02);
  EXPECT_LE(prior.metrics.mean_error("heel"), 0.02);
  EXPECT_LT(prior.metrics.mean_error("knee"), plain.metrics.mean_error("knee"));
  EXPECT_LT(prior.metrics.mean_error("heel"), plain.metrics.mean_error("heel"));
}

TEST(LegModel, TrackedModelAgainstTrueJointCentres) {
  const Trial& trial = synthetic_walk();
  const TrialRun run = run_trial(trial, tracked());
  EXPECT_LE(run.metrics.mean_error("knee_marker"), 0.01);
  EXPECT_LE(run.metrics.max_error("knee_marker"), 0.03);
  EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4);
  EXPECT_LE(mean_joint_error(run, trial, 0, 0, "LHJC"), 0.03);
  EXPECT_LE(mean_joint_error(run, trial, 1, 0, "RHJC"), 0.03);
  EXPECT_LE(mean_joint_error(run, trial, 0, 2, "LAJC"), 0.03);
  EXPECT_LE(mean_joint_error(run, trial, 1, 1, "RKJC", true), 0.03);
}

TEST(LegModel, MissingInputsGiveInvalidInputNeverGarbage) {
  Trial trial = synthetic_walk();
  const std::size_t ltoe = *trial.find("LTOE");
  const std::size_t rasi = *trial.find("RASI");
  const std::size_t lpsi = *trial.find("LPSI");
  const std::size_t rpsi = *trial.find("RPSI");
  for (std::size_t f = 400; f < 420; ++f) trial.frame(f)[ltoe] = Marker::missing();
  for (std::size_t f = 500; f < 510; ++f) trial.frame(f)[rasi] = Marker::missing();
  for (std::string_view v : thesis_variant_names()) {
    const TrialRun run = run_trial(trial, thesis(parse_thesis_variant(v)));
    const LegResult& l = run.frames[410].legs[0];
    EXPECT_EQ(l.status, SolveStatus::InvalidInput) << v;
    EXPECT_TRUE(std::isnan(l.estimated[0].x())) << v;
    EXPECT_TRUE(std::isnan(l.joints[1].x())) << v;
    EXPECT_NE(run.frames[410].legs[1].status, SolveStatus::InvalidInput) << v;
    // Without RASI the pelvis's lateral axis is unknown: both thesis legs report missing input.
    EXPECT_EQ(run.frames[505].legs[0].status, SolveStatus::InvalidInput) << v;
    EXPECT_EQ(run.metrics.legs_invalid, 20u + 20u) << v;
    EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4) << v;
  }
  // The tracked pelvis survives one missing marker of five (Kabsch on the rest), not three.
  for (std::size_t f = 450; f < 460; ++f) {
    trial.frame(f)[lpsi] = Marker::missing();
    trial.frame(f)[rpsi] = Marker::missing();
  }
  const TrialRun run = run_trial(trial, tracked());
  EXPECT_NE(run.frames[505].legs[0].status, SolveStatus::InvalidInput);
  EXPECT_EQ(run.frames[410].legs[0].status, SolveStatus::InvalidInput);  // foot lost its toe
  EXPECT_NE(run.frames[410].legs[1].status, SolveStatus::InvalidInput);
  EXPECT_NE(run.frames[455].legs[1].status, SolveStatus::InvalidInput);  // LASI RASI SACR left
  for (std::size_t f = 450; f < 460; ++f) trial.frame(f)[rasi] = Marker::missing();
  const TrialRun run2 = run_trial(trial, tracked());
  EXPECT_EQ(run2.frames[455].legs[0].status, SolveStatus::InvalidInput);
  EXPECT_TRUE(std::isnan(run2.frames[455].legs[0].estimated[0].x()));
}

TEST(LegModel, UncalibratedTrackerReportsInvalidInput) {
  LegTracker tracker(thesis(ThesisVariant::Prior), synthetic_walk().labels);
  FrameResult out;
  tracker.solve(synthetic_walk().frame(0), out);
  EXPECT_EQ(out.legs[0].status, SolveStatus::InvalidInput);
  EXPECT_FALSE(tracker.calibrated());
}

TEST(LegModel, BadConfigurationIsNamed) {
  const auto& labels = synthetic_walk().labels;
  try {
    (void)LegTracker(thesis(ThesisVariant::Unconstrained, "simplex"), labels);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("simplex"), std::string::npos) << e.what();
  }
  LegModelConfig c = thesis(ThesisVariant::Constrained);
  c.limits[0] = thesis_table2_limits(3);
  EXPECT_THROW((void)LegTracker(c, labels), std::invalid_argument);
  EXPECT_THROW((void)parse_thesis_variant("free"), std::invalid_argument);
  EXPECT_THROW((void)parse_leg_model("full"), std::invalid_argument);
  LegModelConfig preset = thesis(ThesisVariant::Unconstrained);
  preset.marker_set = "optitrack";
  EXPECT_THROW((void)LegTracker(preset, labels), std::invalid_argument);
}

TEST(LegModel, AllocCounterSeesAllocations) {
  test::AllocCounter guard;
  auto p = std::make_unique<int>(1);
  EXPECT_EQ(guard.count(), 1u);
}

TEST(LegModel, PerFrameSolveAllocatesNothing) {
  const Trial& trial = synthetic_walk();
  std::vector<LegModelConfig> configs;
  for (std::string_view alg : solver_names()) {
    for (std::string_view v : thesis_variant_names()) {
      configs.push_back(thesis(parse_thesis_variant(v), std::string(alg)));
    }
    configs.push_back(tracked(std::string(alg)));
  }
  for (const LegModelConfig& config : configs) {
    LegTracker tracker(config, trial.labels);
    (void)tracker.calibrate(trial);
    FrameResult out;
    tracker.solve(trial.frame(0), out);  // first call outside the guard
    test::AllocCounter guard;
    for (std::size_t f = 300; f < 400; ++f) tracker.solve(trial.frame(f), out);
    EXPECT_EQ(guard.count(), 0u) << to_string(config.model) << " " << to_string(config.variant)
                                 << " " << config.algorithm;
  }
}

TEST(LegModel, IdenticalInputGivesIdenticalOutput) {
  const TrialRun a = run_trial(synthetic_walk(), thesis(ThesisVariant::Prior));
  const TrialRun b = run_trial(synthetic_walk(), thesis(ThesisVariant::Prior));
  for (std::size_t f = 0; f < a.frames.size(); f += 37) {
    EXPECT_EQ(a.frames[f].legs[0].joints[1], b.frames[f].legs[0].joints[1]);
  }
}

}  // namespace
}  // namespace legik
