#include "solver/leg_model.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "solver/synthetic_trial.hpp"
#include "solver/trial_runner.hpp"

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

// Per-frame lengths (PosePriorOptions::frame_lengths, session 12): the prior sets the chain's
// lengths each frame, every algorithm keeps them exactly, and the results say which they were.
TEST(LegModel, PriorSolveKeepsTheFramesOwnLengths) {
  for (std::string_view alg : solver_names()) {
    LegModelConfig config = thesis(ThesisVariant::Prior);
    config.algorithm = std::string(alg);
    const TrialRun run = run_trial(synthetic_walk(), config);
    EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4) << alg;
    EXPECT_GT(run.metrics.max_model_length_change(), 1e-3) << alg;  // the lengths do move
    std::size_t checked = 0;
    for (std::size_t f = run.metrics.first_evaluated_frame; f < run.frames.size(); ++f) {
      for (const LegResult& leg : run.frames[f].legs) {
        if (leg.status == SolveStatus::InvalidInput) continue;
        ASSERT_EQ(leg.length_count, leg.joint_count - 1) << alg;
        for (std::size_t j = 0; j < leg.length_count; ++j) {
          EXPECT_NEAR((leg.joints[j + 1] - leg.joints[j]).norm(), leg.lengths[j], 1e-4) << alg << " " << j;
        }
        ++checked;
      }
    }
    EXPECT_GT(checked, 600u) << alg;
    // Off: the calibrated lengths, as the plain variants.
    config.prior.frame_lengths = false;
    const TrialRun fixed = run_trial(synthetic_walk(), config);
    EXPECT_LE(fixed.metrics.max_segment_deviation(), 1e-4) << alg;
    EXPECT_EQ(fixed.metrics.max_model_length_change(), 0.0) << alg;
    EXPECT_EQ(fixed.frames.back().legs[0].length_count, 0u) << alg;
  }
}

TEST(LegModel, PriorBeatsThePlainThesisOnSyntheticGait) {
  const TrialRun plain = run_trial(synthetic_walk(), thesis(ThesisVariant::Unconstrained));
  const TrialRun prior = run_trial(synthetic_walk(), thesis(ThesisVariant::Prior));
  std::printf("synthetic walk: plain knee %.2f heel %.2f cm, prior knee %.2f heel %.2f cm\n",
              100 * plain.metrics.mean_error("knee"), 100 * plain.metrics.mean_error("heel"),
              100 * prior.metrics.mean_error("knee"), 100 * prior.metrics.mean_error("heel"));
  EXPECT_LE(prior.metrics.mean_error("knee"), 0.02);
  EXPECT_LE(prior.metrics.mean_error("heel"), 0.02);
  EXPECT_LT(prior.metrics.mean_error("knee"), plain.metrics.mean_error("knee"));
  EXPECT_LT(prior.metrics.mean_error("heel"), plain.metrics.mean_error("heel"));
}

TEST(LegModel, PriorRootsAtTheHipCentreWithOrWithoutVisibleBackMarkers) {
  // With the sacrum and PSIS markers the regression takes the pelvis's tilt from them; where no
  // frame shows them all (btk FunctionalWalk.c3d) the window is drawn without them, and where
  // none is seen the tilt comes from the up axis: the prior calibrates instead of failing.
  const TrialRun with = run_trial(synthetic_walk(), thesis(ThesisVariant::Prior));
  Trial hidden = synthetic_walk();
  for (const char* name : {"SACR", "LPSI", "RPSI"}) {
    const auto i = hidden.find(name);
    if (!i) continue;
    for (std::size_t f = 0; f < hidden.frame_count; ++f) hidden.frame(f)[*i] = Marker::missing();
  }
  LegTracker tracker(thesis(ThesisVariant::Prior), hidden.labels);
  const CalibrationSummary cal = tracker.calibrate(hidden, CalibrationWindow{});
  EXPECT_NE(cal.note.find("from the up axis"), std::string::npos) << cal.note;
  LegTracker seen(thesis(ThesisVariant::Prior), synthetic_walk().labels);
  const CalibrationSummary cal_seen = seen.calibrate(synthetic_walk(), CalibrationWindow{});
  EXPECT_NE(cal_seen.note.find("ASIS and back markers"), std::string::npos) << cal_seen.note;
  const TrialRun without = run_trial(hidden, thesis(ThesisVariant::Prior));
  std::printf("synthetic walk, prior: knee %.2f / heel %.2f cm with the back markers, %.2f / %.2f without\n",
              100 * with.metrics.mean_error("knee"), 100 * with.metrics.mean_error("heel"),
              100 * without.metrics.mean_error("knee"), 100 * without.metrics.mean_error("heel"));
  EXPECT_LE(without.metrics.mean_error("knee"), 0.03);
  EXPECT_LE(without.metrics.mean_error("heel"), 0.03);
  // The plain variants keep the ASIS root: no note.
  LegTracker plain(thesis(ThesisVariant::Unconstrained), synthetic_walk().labels);
  EXPECT_TRUE(plain.calibrate(synthetic_walk(), CalibrationWindow{}).note.empty());
}

TEST(LegModel, TrackedModelAgainstTrueJointCentres) {
  const Trial& trial = synthetic_walk();
  const TrialRun run = run_trial(trial, tracked());
  std::printf("synthetic walk tracked: knee marker mean %.2f max %.2f cm; LHJC %.2f LAJC %.2f "
              "RKJC %.2f cm\n",
              100 * run.metrics.mean_error("knee_marker"), 100 * run.metrics.max_error("knee_marker"),
              100 * mean_joint_error(run, trial, 0, 0, "LHJC"),
              100 * mean_joint_error(run, trial, 0, 2, "LAJC"),
              100 * mean_joint_error(run, trial, 1, 1, "RKJC", true));
  EXPECT_LE(run.metrics.mean_error("knee_marker"), 0.01);
  EXPECT_LE(run.metrics.max_error("knee_marker"), 0.03);
  EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4);
  EXPECT_LE(mean_joint_error(run, trial, 0, 0, "LHJC"), 0.03);
  EXPECT_LE(mean_joint_error(run, trial, 1, 0, "RHJC"), 0.03);
  EXPECT_LE(mean_joint_error(run, trial, 0, 2, "LAJC"), 0.03);
  EXPECT_LE(mean_joint_error(run, trial, 1, 1, "RKJC", true), 0.03);
  // The toe ends the leg (for the avatar outputs' Foot and Toes): the foot body's toe marker.
  ASSERT_EQ(run.layouts[0].joint_names.back(), "toe");
  EXPECT_LE(mean_joint_error(run, trial, 0, 3, "LTOE"), 0.005);
  EXPECT_LE(mean_joint_error(run, trial, 1, 3, "RTOE"), 0.005);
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

TEST(LegModel, ThesisCliLimitSyntax) {
  const auto limits = parse_joint_limits("1->[30,30,1,1]; 2 -> [10, 10, 10, 10]", 4);
  ASSERT_EQ(limits.size(), 4u);
  EXPECT_FALSE(limits[0].active);
  EXPECT_TRUE(limits[1].active);
  EXPECT_DOUBLE_EQ(limits[1].up_deg, 30.0);
  EXPECT_DOUBLE_EQ(limits[1].right_deg, 1.0);
  EXPECT_DOUBLE_EQ(limits[2].left_deg, 10.0);
  EXPECT_THROW((void)parse_joint_limits("1->[30;30,1,1]", 4), std::invalid_argument);
  EXPECT_THROW((void)parse_joint_limits("4->[1,1,1,1]", 4), std::invalid_argument);
  EXPECT_THROW((void)parse_joint_limits("1->[200,1,1,1]", 4), std::invalid_argument);
  LegModelConfig c = thesis(ThesisVariant::Constrained);
  c.limits[0] = c.limits[1] = parse_joint_limits("0->[20,20,20,20];1->[40,40,5,5]", 4);
  const TrialRun run = run_trial(synthetic_walk(), c);
  EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4);
}

TEST(LegModel, UncalibratedTrackerReportsInvalidInput) {
  LegTracker tracker(thesis(ThesisVariant::Prior), synthetic_walk().labels);
  FrameResult out;
  tracker.solve(synthetic_walk().frame(0), out);
  EXPECT_EQ(out.legs[0].status, SolveStatus::InvalidInput);
  EXPECT_FALSE(tracker.calibrated());
}

TEST(LegModel, TrackedModelEveryPoleSource) {
  const Trial& trial = synthetic_walk();
  for (std::string_view name : {"foot", "pelvis", "both", "regression", "all"}) {
    LegModelConfig c = tracked();
    c.tracked.pole = parse_pole_source(name);
    EXPECT_EQ(to_string(c.tracked.pole), name);
    const TrialRun run = run_trial(trial, c, {.keep_frames = false});
    std::printf("synthetic walk tracked, pole %s: knee marker mean %.2f max %.2f cm\n",
                std::string(name).c_str(), 100 * run.metrics.mean_error("knee_marker"),
                100 * run.metrics.max_error("knee_marker"));
    EXPECT_LE(run.metrics.mean_error("knee_marker"), 0.015) << name;
    EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4) << name;
  }
  EXPECT_THROW((void)parse_pole_source("knee"), std::invalid_argument);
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

TEST(LegModel, IdenticalInputGivesIdenticalOutput) {
  const TrialRun a = run_trial(synthetic_walk(), thesis(ThesisVariant::Prior));
  const TrialRun b = run_trial(synthetic_walk(), thesis(ThesisVariant::Prior));
  for (std::size_t f = 0; f < a.frames.size(); f += 37) {
    EXPECT_EQ(a.frames[f].legs[0].joints[1], b.frames[f].legs[0].joints[1]);
  }
}

}  // namespace
}  // namespace legik
