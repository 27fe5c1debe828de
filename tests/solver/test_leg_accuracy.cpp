// Accuracy of the leg models on the shared real gait trials, against their measured markers,
// on the frames after the calibration window only. Prints one table row per run (the source of
// docs/accuracy.md).
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "solver/trial_runner.hpp"
#include "tests/solver/real_trials.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

void print_row(const std::string& trial, const TrialRun& run) {
  const TrialMetrics& m = run.metrics;
  const bool tracked = run.config.model == LegModelKind::Tracked;
  const std::string knee = tracked ? "knee_marker" : "knee";
  std::printf("| %s | %s | %s | %s | %.1f / %.1f / %.1f | %s | %.4f | %zu | %.0f | %.2f | %.2f |\n",
              trial.c_str(), std::string(to_string(run.config.model)).c_str(),
              tracked ? "-" : std::string(to_string(run.config.variant)).c_str(),
              run.config.algorithm.c_str(), 100 * m.mean_error(knee), 100 * m.p95_error(knee),
              100 * m.max_error(knee),
              tracked ? "-"
                      : (std::to_string(100 * m.mean_error("heel")).substr(0, 4) + " / " +
                         std::to_string(100 * m.p95_error("heel")).substr(0, 4) + " / " +
                         std::to_string(100 * m.max_error("heel")).substr(0, 4))
                            .c_str(),
              1000 * m.max_segment_deviation(), m.frames_evaluated, m.iterations.median,
              m.leg_solve_us.median, m.frame_solve_us.median);
}

//! Every leg either has a finite pose or reports missing input with NaN estimates.
//! The per-frame segment lengths of a prior run: each segment's range of the lengths the model
//! gave the solver, against the calibrated length (cm).
void print_model_lengths(const std::string& what, const TrialRun& run) {
  std::printf("  %s model lengths: max change %.2f cm;", what.c_str(), 100 * run.metrics.max_model_length_change());
  for (const SegmentMetrics& s : run.metrics.segments) {
    std::printf(" %s %.2f..%.2f (cal %.2f)", s.name.c_str(), 100 * s.min_model_length, 100 * s.max_model_length,
                100 * s.calibrated_length);
  }
  std::printf("\n");
}

void expect_no_garbage(const TrialRun& run, const std::string& what) {
  for (const FrameResult& f : run.frames) {
    for (const LegResult& leg : f.legs) {
      if (leg.status == SolveStatus::InvalidInput) {
        ASSERT_TRUE(std::isnan(leg.estimated[0].x())) << what;
      } else {
        for (std::size_t j = 0; j < leg.joint_count; ++j) ASSERT_TRUE(all_finite(leg.joints[j])) << what;
      }
    }
  }
}

TEST(SeparateCalibration, StaticPluginGaitTrialCalibratesTheWalk) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial cal = test::load_c3d_trial(data / "c3d/btk/PiG/PiG_Calibration-FlatFoot-Full.c3d");
  const Trial walk = test::load_c3d_trial(data / "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d");
  ASSERT_NE(cal.find("LKNE"), walk.find("LKNE"));  // different label order: resolved per trial
  TrialRunOptions options;
  options.calibration_trial = &cal;
  const TrialRun run = run_trial(walk, LegModelConfig{}, options);
  EXPECT_EQ(run.metrics.frames_evaluated, walk.frame_count);
  EXPECT_EQ(run.calibration.source, cal.source);
  EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4);
  EXPECT_EQ(run.metrics.legs_invalid, 0u);
  // Same subject: the static trial's lengths land within 2 cm of the walk's own calibration.
  const TrialRun own = run_trial(walk, LegModelConfig{});
  for (std::size_t s = 0; s < 3; ++s) {
    EXPECT_NEAR(run.layouts[0].segment_lengths[s], own.layouts[0].segment_lengths[s], 0.02) << s;
  }
}

class RealTrials : public ::testing::TestWithParam<std::string> {};

//! The FABRIK prior's knee and heel means (m) of session 11, with the calibrated lengths: what
//! PosePriorOptions::frame_lengths = false must still give (printed to 0.01 mm).
struct PriorMeans {
  const char* trial;
  double knee;
  double heel;
};
constexpr PriorMeans kFixedLengthPrior[] = {
    {"btk/PiG/PiG_Motion-FlatFoot-Full.c3d", 0.01618, 0.02188},
    {"btk/PiG/PiG_Motion3_FF.c3d", 0.00877, 0.01344},
    {"osim/walking2.c3d", 0.01302, 0.02115},
    {"pycgm/Movement_trial.c3d", 0.02032, 0.03216},
    {"bzoo/HC002D06.c3d", 0.00803, 0.01404},
    {"c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d", 0.01313, 0.01643},
};

//! The FABRIK prior's knee and heel means (m) of session 12 (per-frame lengths, no mirror offset,
//! velocity weight 0.1 s): what PosePriorOptions::mirror_offset = 0 with velocity_weight_s = 0.1
//! must still give (printed to 0.01 mm).
constexpr PriorMeans kSession12Prior[] = {
    {"btk/PiG/PiG_Motion-FlatFoot-Full.c3d", 0.01527, 0.01649},
    {"btk/PiG/PiG_Motion3_FF.c3d", 0.00790, 0.00741},
    {"osim/walking2.c3d", 0.01190, 0.01632},
    {"pycgm/Movement_trial.c3d", 0.01986, 0.03151},
    {"bzoo/HC002D06.c3d", 0.00615, 0.00947},
    {"c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d", 0.01269, 0.01152},
};

//! The FABRIK prior's knee and heel means (m) of session 13's first round (mirror offset,
//! velocity weight 0.15 s, no toe height in the key): what PosePriorOptions::toe_height_weight = 0
//! must still give (printed to 0.01 mm).
constexpr PriorMeans kSession13Prior[] = {
    {"btk/PiG/PiG_Motion-FlatFoot-Full.c3d", 0.01286, 0.01446},
    {"btk/PiG/PiG_Motion3_FF.c3d", 0.00772, 0.00751},
    {"osim/walking2.c3d", 0.01092, 0.01478},
    {"pycgm/Movement_trial.c3d", 0.01928, 0.02730},
    {"bzoo/HC002D06.c3d", 0.00614, 0.00845},
    {"c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d", 0.01146, 0.00958},
};

//! The recorded means of `table` for `trial` (EXPECT_NEAR to 0.01 mm); false when not recorded.
template <std::size_t N>
bool expect_recorded(const PriorMeans (&table)[N], const std::string& trial, const TrialRun& run,
                     const std::string& what) {
  for (const PriorMeans& m : table) {
    if (trial != m.trial) continue;
    EXPECT_NEAR(run.metrics.mean_error("knee"), m.knee, 1e-5) << what;
    EXPECT_NEAR(run.metrics.mean_error("heel"), m.heel, 1e-5) << what;
    return true;
  }
  return false;
}

TEST_P(RealTrials, ThesisModelEveryVariantAndAlgorithm) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial trial = test::load_c3d_trial(data / "c3d" / GetParam());
  double plain_knee = 0.0;
  for (std::string_view alg : solver_names()) {
    for (std::string_view v : thesis_variant_names()) {
      LegModelConfig config;
      config.variant = parse_thesis_variant(v);
      config.algorithm = std::string(alg);
      const TrialRun run = run_trial(trial, config);
      print_row(GetParam(), run);
      const std::string what = GetParam() + " " + std::string(v) + " " + std::string(alg);
      EXPECT_GT(run.metrics.frames_evaluated, 50u) << what;
      EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4) << what;
      expect_no_garbage(run, what);
      if (config.variant == ThesisVariant::Unconstrained && alg == "fabrik") {
        plain_knee = run.metrics.mean_error("knee");
      }
      // Bounded work (issue 13): the iteration cap (30; lsq counts FABRIK's iterations and its
      // Levenberg-Marquardt steps) is not reached at the median on any row; measured medians
      // 2-13 (constrained fabrik/ccd about 10, before: 30).
      EXPECT_LT(run.metrics.iterations.median, 15.0) << what;
      if (config.variant == ThesisVariant::Prior) {
        std::printf("  %s knee mean %.4f heel mean %.4f m\n", what.c_str(), run.metrics.mean_error("knee"),
                    run.metrics.mean_error("heel"));
        print_model_lengths(what, run);
      }
      if (config.variant == ThesisVariant::Prior && alg == "lsq") {
        // The regression of docs/accuracy.md fixed: lsq with the prior at least as accurate as
        // the FABRIK targets (measured knee 1.6-2.4 cm, heel 1.8-3.1 cm; before 3.4-5.0 / 3.4-4.6;
        // session 8: knee 1.57-2.44 cm, heel 1.83-3.14 cm; session 9, the chain rooted at the
        // regressed hip centre: knee 0.88-1.94 cm, heel 1.20-2.89 cm).
        // Session 11 (the k-NN slope term and the exact-length seed): knee 0.87-1.85 cm, heel
        // 1.20-2.97 cm. Session 12 (per-frame segment lengths): knee 0.61-1.73 cm, heel
        // 0.80-2.83 cm. Session 13 (mirror offset, velocity weight 0.15 s): knee 0.61-1.64 cm, heel
        // 0.74-2.55 cm; round 2 (the toe's height in the key): knee 0.61-1.52 cm, heel 0.74-2.56 cm.
        EXPECT_LE(run.metrics.mean_error("knee"), 0.016) << what;
        EXPECT_LE(run.metrics.mean_error("heel"), 0.026) << what;
      }
      if (config.variant == ThesisVariant::Prior && alg == "fabrik") {
        // Issue targets for the best thesis variant: knee mean <= 4 cm, heel mean <= 5 cm; guarded
        // at the measured level since the prior's pose is turned toward the toe (session 8:
        // knee 1.54-2.73 cm, heel 1.81-3.45 cm; before 1.61-3.03 / 1.84-3.84; session 9, the chain
        // rooted at the regressed hip centre: knee 0.80-2.26 cm, heel 1.38-3.24 cm; session 11,
        // the k-NN slope term and the exact-length seed: knee 0.80-2.03 cm, heel 1.34-3.22 cm;
        // session 12, per-frame segment lengths: knee 0.62-1.99 cm, heel 0.74-3.15 cm; session 13,
        // mirror offset and velocity weight 0.15 s: knee 0.61-1.93 cm, heel 0.75-2.73 cm; its round
        // 2, the toe's height in the key: knee 0.62-1.71 cm, heel 0.75-2.72 cm).
        EXPECT_LE(run.metrics.mean_error("knee"), 0.018) << what;
        EXPECT_LE(run.metrics.mean_error("heel"), 0.028) << what;
        EXPECT_LT(run.metrics.mean_error("knee"), plain_knee) << what;
        // Session 13's mirror offset and velocity weight 0.15 s were kept because together they
        // lower the six trials' knee and heel means or raise one by at most 0.02 cm (FABRIK;
        // measured: PiG_Motion3_FF's heel +0.010 cm, every other mean lower). Without them, the
        // prior is session 12's to the digit.
        // Session 13's round 2, the toe's height above the other toe in the key, was kept because
        // it lowers the six trials' knee and heel sum (by 0.50 cm) and raises no mean by more than
        // 0.02 cm (measured: PiG_Motion-FlatFoot-Full's knee +0.019 cm, HC002D06's +0.004 / heel
        // +0.004 cm). Without it, the prior is round 1's to the digit.
        LegModelConfig round1 = config;
        round1.prior.toe_height_weight = 0.0;
        const TrialRun r1 = run_trial(trial, round1);
        std::printf("  %s knee mean %.5f heel %.5f without the toe height\n", what.c_str(),
                    r1.metrics.mean_error("knee"), r1.metrics.mean_error("heel"));
        EXPECT_LE(run.metrics.mean_error("knee"), r1.metrics.mean_error("knee") + 2e-4) << what;
        EXPECT_LE(run.metrics.mean_error("heel"), r1.metrics.mean_error("heel") + 2e-4) << what;
        EXPECT_TRUE(expect_recorded(kSession13Prior, GetParam(), r1, what + " (session 13, round 1)")) << what;
        LegModelConfig session12 = round1;
        session12.prior.mirror_offset = 0.0;
        session12.prior.velocity_weight_s = 0.1;
        const TrialRun s12 = run_trial(trial, session12);
        // Session 12's per-frame lengths were kept because they lower or keep every knee and heel
        // mean of these six trials (FABRIK); turned off, the prior is session 11's to the digit.
        LegModelConfig fixed_lengths = session12;
        fixed_lengths.prior.frame_lengths = false;
        const TrialRun fixed = run_trial(trial, fixed_lengths);
        // Session 11's two prior changes were kept because together they lower or keep every
        // knee and heel mean of these six trials (FABRIK): checked against the prior without them.
        LegModelConfig before = fixed_lengths;
        before.prior.knn_slope = 0.0;
        before.prior.exact_length_seed = false;
        const TrialRun old = run_trial(trial, before);
        std::printf("  %s knee mean %.5f (%.5f without the mirror offset at velocity weight 0.1 s, %.5f also with "
                    "the calibrated lengths, %.5f also without the slope term and exact-length seed), heel %.5f "
                    "(%.5f, %.5f, %.5f)\n",
                    what.c_str(), run.metrics.mean_error("knee"), s12.metrics.mean_error("knee"),
                    fixed.metrics.mean_error("knee"), old.metrics.mean_error("knee"), run.metrics.mean_error("heel"),
                    s12.metrics.mean_error("heel"), fixed.metrics.mean_error("heel"), old.metrics.mean_error("heel"));
        EXPECT_LE(run.metrics.mean_error("knee"), s12.metrics.mean_error("knee") + 2e-4) << what;
        EXPECT_LE(run.metrics.mean_error("heel"), s12.metrics.mean_error("heel") + 2e-4) << what;
        EXPECT_LE(s12.metrics.mean_error("knee"), fixed.metrics.mean_error("knee") + 2e-5) << what;
        EXPECT_LE(s12.metrics.mean_error("heel"), fixed.metrics.mean_error("heel") + 2e-5) << what;
        EXPECT_EQ(fixed.metrics.max_model_length_change(), 0.0) << what;
        EXPECT_LE(fixed.metrics.mean_error("knee"), old.metrics.mean_error("knee") + 2e-5) << what;
        EXPECT_LE(fixed.metrics.mean_error("heel"), old.metrics.mean_error("heel") + 2e-5) << what;
        EXPECT_TRUE(expect_recorded(kSession12Prior, GetParam(), s12, what + " (session 12)")) << what;
        EXPECT_TRUE(expect_recorded(kFixedLengthPrior, GetParam(), fixed, what + " (session 11)")) << what;
      }
    }
  }
}

//! The tracked model's FABRIK knee-marker mean and max (m) of session 11, before the ankle hinge
//! (docs/accuracy.md, "Tracked model (session 11)").
const std::map<std::string, std::pair<double, double>> kTrackedSession11 = {
    {"btk/PiG/PiG_Motion-FlatFoot-Full.c3d", {0.0093, 0.0331}},
    {"btk/PiG/PiG_Motion3_FF.c3d", {0.0081, 0.0284}},
    {"osim/walking2.c3d", {0.0098, 0.0415}},
    {"pycgm/Movement_trial.c3d", {0.0117, 0.0452}},
    {"bzoo/HC002D06.c3d", {0.0115, 0.0299}},
    {"c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d", {0.0066, 0.0185}},
};
//! The same with the ankle hinge, before the near-extension blend (session 13, base 0c7212d;
//! docs/accuracy.md, "Round 3 (near full extension)").
const std::map<std::string, std::pair<double, double>> kTrackedSession13 = {
    {"btk/PiG/PiG_Motion-FlatFoot-Full.c3d", {0.0089, 0.0319}},
    {"btk/PiG/PiG_Motion3_FF.c3d", {0.0069, 0.0207}},
    {"osim/walking2.c3d", {0.0090, 0.0370}},
    {"pycgm/Movement_trial.c3d", {0.0117, 0.0307}},
    {"bzoo/HC002D06.c3d", {0.0110, 0.0278}},
    {"c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d", {0.0065, 0.0197}},
};

TEST_P(RealTrials, TrackedModelKneeMarker) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial trial = test::load_c3d_trial(data / "c3d" / GetParam());
  for (std::string_view alg : solver_names()) {
    LegModelConfig config;
    config.model = LegModelKind::Tracked;
    config.algorithm = std::string(alg);
    const TrialRun run = run_trial(trial, config);
    print_row(GetParam(), run);
    const std::string what = GetParam() + " tracked " + std::string(alg);
    EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4) << what;
    expect_no_garbage(run, what);
    std::printf("  %s knee_marker mean %.4f max %.4f m\n", what.c_str(),
                run.metrics.mean_error("knee_marker"), run.metrics.max_error("knee_marker"));
    // Measured with the residual kernel and the hip pinned to the window's excitation (session
    // 10, round 2): 0.67-1.17 cm mean, 1.78-4.58 cm max (pycgm/Movement_trial 1.17 / 4.58 cm the
    // largest; docs/accuracy.md); session 11, the kernel's angle ridge 0.3: 0.66-1.17 cm mean
    // (ccd on HC002D06 1.17), 1.85-4.52 cm max (Movement_trial); session 12, the ankle hinge:
    // 0.65-1.17 cm mean (Movement_trial), 1.97-3.70 cm max (osim/walking2; ccd on HC002D06
    // 3.66); session 13, round 3 (the near-extension blend): 0.63-1.11 cm mean (Movement_trial),
    // 2.07-3.71 cm max (walking2), every solver. Guarded at the measured level, tightened from
    // 1.20 cm / 4.6 cm (and from the first targets of 2 / 5 cm), the mean guard from
    // 1.20 to 1.15 cm in session 13; the max guard is inside the 4 cm target.
    EXPECT_LE(run.metrics.mean_error("knee_marker"), 0.0115) << what;
    EXPECT_LE(run.metrics.max_error("knee_marker"), 0.039) << what;
    if (alg == "fabrik") {
      // The kernel is what moves it: without it 0.83-1.51 cm mean on these trials.
      LegModelConfig affine_config = config;
      affine_config.tracked.residual_kernel = false;
      const TrialRun affine = run_trial(trial, affine_config);
      EXPECT_LT(run.metrics.mean_error("knee_marker"), affine.metrics.mean_error("knee_marker")) << what;
      // Without the near-extension blend: session 13's figures before it, to the printed digit.
      config.tracked.extension_blend = false;
      const TrialRun no_blend = run_trial(trial, config);
      const auto s13 = kTrackedSession13.find(GetParam());
      ASSERT_NE(s13, kTrackedSession13.end()) << what;
      EXPECT_NEAR(no_blend.metrics.mean_error("knee_marker"), s13->second.first, 5e-5) << what;
      EXPECT_NEAR(no_blend.metrics.max_error("knee_marker"), s13->second.second, 5e-5) << what;
      // Without the ankle hinge as well: session 11's figures, to the printed digit.
      config.tracked.ankle_hinge = false;
      const TrialRun no_hinge = run_trial(trial, config);
      const auto old = kTrackedSession11.find(GetParam());
      ASSERT_NE(old, kTrackedSession11.end()) << what;
      EXPECT_NEAR(no_hinge.metrics.mean_error("knee_marker"), old->second.first, 5e-5) << what;
      EXPECT_NEAR(no_hinge.metrics.max_error("knee_marker"), old->second.second, 5e-5) << what;
    }
  }
}

// Gait trials the tracked model's defaults were NOT chosen on (docs/accuracy.md, "held-out").
// HC036A10 guards the flexion clamp: without it the bend laws extrapolated past the window's
// straightest leg and the knee marker was off by 11.4 cm.
TEST(TrackedHeldOut, KneeMarkerWithinTheTargetsOnTrialsNotUsedForTuning) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  for (const char* file : {"c3d/bzoo/HC036A10.c3d", "c3d/c3dorg/sample00/codamotion_gaitwands_19970212.c3d",
                           "c3d/c3dorg/sample00/codamotion_gaitwands_20150204.c3d", "c3d/c3dorg/sample09/PlugInC3D.c3d",
                           "c3d/gaitalytics/test_small.c3d", "trc/osim/motion_capture_walk.trc"}) {
    LegModelConfig config;
    config.model = LegModelKind::Tracked;
    const TrialRun run = run_trial(load_trial(data / file), config);
    print_row(file, run);
    std::printf("  %s knee_marker mean %.4f max %.4f m\n", file, run.metrics.mean_error("knee_marker"),
                run.metrics.max_error("knee_marker"));
    EXPECT_GT(run.metrics.frames_evaluated, 50u) << file;
    // Measured with the residual kernel (session 10): 0.71-1.14 cm mean, 2.93-4.81 cm max
    // (codamotion_gaitwands_19970212 4.81 cm; 5.11 cm before it); session 11 (angle ridge 0.3):
    // 0.70-1.14 cm, 2.73-4.79 cm; session 12 (the ankle hinge): 0.68-1.10 cm, 2.11-4.62 cm;
    // session 13, round 3 (the near-extension blend): 0.67-1.10 cm, 2.28-4.62 cm.
    // Guards at the measured level, tightened from 2.0 cm / 5.2 cm.
    EXPECT_LE(run.metrics.mean_error("knee_marker"), 0.0115) << file;
    EXPECT_LE(run.metrics.max_error("knee_marker"), 0.047) << file;
  }
}

// The thesis prior variant on the trials its defaults were NOT chosen on (analogfpscale04 among
// them: no thesis-model rule was designed from it). Prints the exact means. Session 9 (chain
// rooted at the regressed hip centre) measured FABRIK knee 1.04-3.61 cm, heel 1.60-3.28 cm, lsq
// knee 1.09-3.53 cm, heel 1.28-4.10 cm (analogfpscale04 the worst of both); guarded ~10 % above.
// Session 11 (k-NN slope term, exact-length seed): FABRIK knee 1.00-3.65 cm, heel 1.53-3.22 cm,
// lsq knee 1.07-3.54 cm, heel 1.28-3.76 cm; the guards stay. Session 12 (per-frame segment
// lengths): FABRIK knee 0.87-3.65 cm, heel 0.98-2.83 cm, lsq knee 0.81-3.55 cm, heel
// 0.92-3.73 cm; the guards stay. Session 13 (mirror offset, velocity weight 0.15 s; chosen on the
// six shared trials): FABRIK knee 0.78-2.88 cm, heel 0.89-2.58 cm, lsq knee 0.79-2.86 cm, heel
// 0.80-2.91 cm; guarded at 3.2 / 3.2 cm.
TEST(ThesisPriorHeldOut, KneeAndHeelOnTrialsNotUsedForTuning) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  for (const char* file : {"c3d/bzoo/HC036A10.c3d", "c3d/c3dorg/sample00/codamotion_gaitwands_19970212.c3d",
                           "c3d/c3dorg/sample00/codamotion_gaitwands_20150204.c3d", "c3d/c3dorg/sample09/PlugInC3D.c3d",
                           "c3d/gaitalytics/test_small.c3d", "trc/osim/motion_capture_walk.trc",
                           "c3d/c3dorg/sample25/analogfpscale04.c3d"}) {
    const Trial trial = load_trial(data / file);
    for (const char* alg : {"fabrik", "lsq"}) {
      LegModelConfig config;
      config.variant = ThesisVariant::Prior;
      config.algorithm = alg;
      const TrialRun run = run_trial(trial, config);
      print_row(file, run);
      std::printf("  %s prior %s knee mean %.4f heel mean %.4f m\n", file, alg, run.metrics.mean_error("knee"),
                  run.metrics.mean_error("heel"));
      print_model_lengths(std::string(file) + " prior " + alg, run);
      EXPECT_GT(run.metrics.frames_evaluated, 50u) << file << " " << alg;
      EXPECT_LE(run.metrics.max_segment_deviation(), 1e-4) << file << " " << alg;
      EXPECT_LE(run.metrics.mean_error("knee"), 0.032) << file << " " << alg;
      EXPECT_LE(run.metrics.mean_error("heel"), 0.032) << file << " " << alg;
    }
  }
}

// c3dorg/sample25/analogfpscale04.c3d: its left leg stands still through the calibration window
// (hip-ankle distance 0.811-0.813 m) while the right one walks; fitted to that one pose, the
// bend laws were 20-57 degrees off in every later swing (3.77 cm mean, 14.8 cm max). With the
// right leg's window samples mirrored in (TrackedOptions::mirror_static_leg) it measures 2.00 cm
// mean and 4.72 cm max (docs/accuracy.md, "Accuracy round 2 (session 8)"; 2.01 / 4.65 cm with
// the residual kernel of session 10). The trial was held out
// until session 8; the static-leg rule was designed from its diagnosis, so it no longer is.
TEST(TrackedStaticLeg, LearnsTheBendFromTheOtherLegOnAnalogfpscale04) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const char* file = "c3d/c3dorg/sample25/analogfpscale04.c3d";
  const Trial trial = load_trial(data / file);
  LegModelConfig config;
  config.model = LegModelKind::Tracked;
  const TrialRun run = run_trial(trial, config);
  print_row(file, run);
  std::printf("  %s knee_marker mean %.4f max %.4f m\n", file, run.metrics.mean_error("knee_marker"),
              run.metrics.max_error("knee_marker"));
  EXPECT_GT(run.metrics.frames_evaluated, 200u);
  // 1.78 / 4.31 cm since the hip centre is pinned to the window's excitation (session 10, round
  // 2: this leg hardly swept the knee marker, so its hip follows the regression); was 0.021 / 0.05.
  // 1.80 / 4.32 cm with the kernel's angle ridge 0.3 (session 11; 1.78 / 4.29 before); 1.62 /
  // 4.30 cm with the ankle hinge (session 12); 1.56 / 4.25 cm with the near-extension blend
  // (session 13, round 3; guard tightened from 0.017).
  EXPECT_LE(run.metrics.mean_error("knee_marker"), 0.016);
  EXPECT_LE(run.metrics.max_error("knee_marker"), 0.045);
  config.tracked.mirror_static_leg = false;
  const TrialRun off = run_trial(trial, config);
  EXPECT_GT(off.metrics.max_error("knee_marker"), 0.10);  // the rule is what moves it (14.8 cm)
}

std::string trial_test_name(const ::testing::TestParamInfo<std::string>& param_info) {
  std::string name;
  for (char c : param_info.param) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Gait, RealTrials, ::testing::ValuesIn(test::real_gait_trials_for_this_build()),
                         trial_test_name);

}  // namespace
}  // namespace legik
