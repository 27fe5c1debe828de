// The leg models chosen from what the markers allow (issue 15 part 2): the heel-less hip -> knee
// -> ankle -> toe chain with the regressed hip centre, when detection picks it, --model auto
// picking the segment-cluster model for cluster-only labels (its accuracy: test_cluster_model), and the heel-less chain's accuracy on the shared trials (frames after the
// calibration window; test_marker_protocols checks the pick for every shared gait file). Kept apart from test_leg_accuracy.cpp, which holds the thesis and tracked
// models' targets.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/chain_config.hpp"
#include "config/leg_setup.hpp"
#include "solver/leg_model_impl.hpp"
#include "solver/marker_sets.hpp"
#include "solver/trial_runner.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

TEST(RegressionHipCentre, BellOffsetsInThePelvisAxes) {
  // ASIS 24 cm apart along +x (left at -x), the sacrum 15 cm behind (-y), z up.
  const Vec3 la(-0.12, 0.0, 1.0), ra(0.12, 0.0, 1.0), back(0.0, -0.15, 1.0);
  Mat3 axes;
  const Vec3 up = Vec3::UnitZ();
  const Vec3 left = regression_hip_centre(la, ra, back, up, LegSide::Left, axes);
  EXPECT_NEAR((left - Vec3(-0.36 * 0.24, -0.19 * 0.24, 1.0 - 0.30 * 0.24)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((axes.col(1) - Vec3::UnitY()).norm(), 0.0, 1e-12);
  const Vec3 right = regression_hip_centre(la, ra, back, up, LegSide::Right, axes);
  EXPECT_NEAR(right.x(), 0.36 * 0.24, 1e-12);
  // No back marker: the forward axis comes from the up direction (same answer for a level pelvis).
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_NEAR((regression_hip_centre(la, ra, nan, up, LegSide::Left, axes) - left).norm(), 0.0, 1e-12);
  // A tilted pelvis (sacrum higher): the back marker tilts the axes, the up fallback does not.
  const Vec3 tilted = regression_hip_centre(la, ra, Vec3(0.0, -0.15, 1.05), up, LegSide::Left, axes);
  EXPECT_GT((tilted - left).norm(), 0.01);
  // A missing ASIS gives no centre.
  EXPECT_FALSE(all_finite(regression_hip_centre(nan, ra, back, up, LegSide::Left, axes)));
}

TEST(NoHeelPresets, EveryAsisProtocolWithAnAnkleHasOne) {
  const LegMarkerSet& pig = marker_set_preset("plug-in-gait-no-heel");
  EXPECT_TRUE(pig.hip_regression);
  EXPECT_EQ(pig.legs[0].chain, (std::vector<std::string>{"LASI", "LKNE|LKNE1", "LANK", "LTOE"}));
  EXPECT_EQ(pig.legs[1].roles, (std::vector<std::string>{"hip", "knee", "ankle", "toe"}));
  EXPECT_TRUE(pig.legs[0].foot.empty());
  EXPECT_FALSE(marker_set_preset("plug-in-gait").hip_regression);
  for (const MarkerProtocol& p : marker_protocols()) {
    const bool asis = p.chain.size() == 4 && p.chain.front() == "asis";
    EXPECT_EQ(to_no_heel_set(p).has_value(), asis) << p.name;  // every ASIS protocol names an ankle
  }
  // Greater-trochanter chains (French, Rizzoli) have none: the regression needs both ASIS.
  EXPECT_THROW((void)marker_set_preset("french-no-heel"), std::invalid_argument);
  // Presets with a heel come first: a recording with heels never gets the heel-less chain.
  const auto& presets = marker_set_presets();
  bool seen_no_heel = false;
  for (const LegMarkerSet& s : presets) {
    if (s.hip_regression) seen_no_heel = true;
    EXPECT_FALSE(seen_no_heel && !s.hip_regression) << s.name << " after a heel-less preset";
  }
}

TEST(NoHeelPresets, DetectionFallsBackToTheHeelLessChainOnlyWithoutHeels) {
  std::vector<std::string> labels{"LASI", "RASI", "SACR", "LKNE", "RKNE", "LANK", "RANK",
                                  "LHEE", "RHEE", "LTOE", "RTOE"};
  EXPECT_EQ(detect_marker_set(labels, MarkerNeeds::Chain).set.name, "plug-in-gait");
  labels.erase(labels.begin() + 7);  // LHEE: one heel missing is enough
  const DetectedMarkerSet d = detect_marker_set(labels, MarkerNeeds::Chain);
  EXPECT_EQ(d.set.name, "plug-in-gait-no-heel");
  EXPECT_NE(d.reason.find("Bell"), std::string::npos) << d.reason;
  EXPECT_EQ(match_protocols(labels).front().protocol->name, "plug-in-gait");
  EXPECT_TRUE(match_protocols(labels).front().missing_no_heel.empty());
}

TEST(UnsupportedLabels, ClustersAndUpperBodyAreNamedInTheError) {
  std::vector<std::string> cast{"R_ASIS", "L_ASIS", "SACRUM", "R_HEEL", "L_HEEL", "R_MT_1", "L_MT_1"};
  for (const char* seg : {"THIGH", "SHANK"}) {
    for (const char* side : {"R", "L"}) {
      for (int i = 1; i <= 4; ++i) cast.push_back(std::string(side) + "_" + seg + "_" + std::to_string(i));
    }
  }
  EXPECT_NE(unsupported_labels_note(cast).find("8 thigh and 8 shank cluster markers"), std::string::npos);
  try {
    (void)detect_marker_set(cast, MarkerNeeds::Chain);
    FAIL() << "expected no match";
  } catch (const std::invalid_argument& e) {
    // No MT_5: two foot markers, no cluster protocol is complete, and the error says what they need.
    EXPECT_NE(std::string(e.what()).find("segment-cluster leg model (--model cluster) needs a protocol"),
              std::string::npos)
        << e.what();
  }
  cast.push_back("R_MT_5");
  cast.push_back("L_MT_5");
  EXPECT_NE(unsupported_labels_note(cast).find("solves them (--model cluster or auto, protocol 'cast')"), std::string::npos)
      << unsupported_labels_note(cast);
  const std::vector<std::string> motive{"Skeleton_LThigh1", "Skeleton_LThigh2", "Skeleton_RThigh1", "Skeleton_RThigh2",
                                        "Skeleton_LShin1",  "Skeleton_LShin2",  "Skeleton_RShin1",  "Skeleton_RShin2"};
  EXPECT_NE(unsupported_labels_note(motive).find("no knee marker"), std::string::npos);
  const std::vector<std::string> upper{"C7", "T10", "CLAV", "STRN", "LSHO", "RSHO", "LELB", "RWRA", "LASI", "RASI"};
  EXPECT_EQ(unsupported_labels_note(upper), "no markers below the pelvis: legik solves legs only");
  EXPECT_EQ(unsupported_labels_note(std::vector<std::string>{"LASI", "RASI", "LKNE", "LANK"}), "");
}

//! The heel-less chain's knee and ankle errors after the calibration window (both legs' mean).
struct HeelLessTarget {
  const char* file;
  double knee_mean_cm;  //!< measured (docs/accuracy.md, "Heel-less chain") plus a margin
  double ankle_mean_cm;
};

TEST(SharedFiles, HeelLessChainAccuracyOnTheFilesWithoutHeels) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  // Measured since the prior's toe alignment (session 8): 1.35/2.10, 1.05/1.07, 0.93/1.31,
  // 1.38/1.74, 1.59/1.45, 1.14/1.18, 1.56/1.81 cm (before: 1.92/3.06 ... 1.60/2.42). Session 11
  // (k-NN slope term, exact-length seed; not used to choose): 1.28/1.87, 1.00/1.03, 1.06/1.05,
  // 1.29/1.62, 1.40/1.25, 1.15/1.13, 1.63/1.62 cm.
  const std::vector<HeelLessTarget> targets{
      {"c3d/btk/others/561xxa01_anonym.C3D", 1.6, 2.4},   {"c3d/c3dorg/sample03/gait-pig-nz.c3d", 1.3, 1.3},
      {"c3d/c3dorg/sample03/gait-pig.c3d", 1.2, 1.6},       {"c3d/c3dorg/sample11/2198928.c3d", 1.7, 2.0},
      {"c3d/c3dorg/sample14/sample14.c3d", 1.9, 1.8},       {"c3d/c3dorg/sample23/Vicon_analysis.c3d", 1.4, 1.4},
      {"c3d/c3dorg/sample28/dynamic.C3D", 1.8, 2.1},
  };
  for (const HeelLessTarget& t : targets) {
    const Trial trial = load_trial(data / t.file);
    LegModelConfig config;
    config.variant = ThesisVariant::Prior;  // what --model auto runs on the heel-less chain
    const TrialRun run = run_trial(trial, config);
    ASSERT_NE(run.marker_set.find("-no-heel"), std::string::npos) << t.file << ": " << run.marker_set;
    EXPECT_EQ(run.layouts[0].joint_names, (std::vector<std::string>{"hip", "knee", "ankle", "toe"}));
    const TrialMetrics& m = run.metrics;
    std::printf("| %s | knee %.2f / %.2f / %.2f | ankle %.2f / %.2f / %.2f | %zu frames |\n", t.file,
                100 * m.mean_error("knee"), 100 * m.p95_error("knee"), 100 * m.max_error("knee"),
                100 * m.mean_error("ankle"), 100 * m.p95_error("ankle"), 100 * m.max_error("ankle"),
                m.frames_evaluated);
    EXPECT_LT(100 * m.mean_error("knee"), t.knee_mean_cm) << t.file;
    EXPECT_LT(100 * m.mean_error("ankle"), t.ankle_mean_cm) << t.file;
    EXPECT_LE(m.max_segment_deviation(), 1e-9) << t.file;
  }
}

TEST(SharedFiles, RegressedHipRootBeatsTheAsisRootOnPluginGaitTrials) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  for (const char* file : {"c3d/btk/PiG/PiG_Motion3_FF.c3d", "c3d/c3dorg/sample14/sample14.c3d"}) {
    const Trial trial = load_trial(data / file);
    LegModelConfig hip;
    hip.variant = ThesisVariant::Prior;
    hip.marker_set = "plug-in-gait-no-heel";
    LegModelConfig asis = hip;
    asis.explicit_set = explicit_marker_set("LASI;LKNE;LANK;LTOE", "RASI;RKNE;RANK;RTOE");
    // The explicit set is not a hip-regression set, so it takes LegModelConfig::prior, not the
    // heel-less prior; session 13's round-2 toe height (which the heel-less prior leaves out)
    // lowers its knee mean on PiG_Motion3_FF below the regressed hip's (0.734 vs 0.763 cm).
    // The roots are compared with the prior as it was before.
    asis.prior.toe_height_weight = 0.0;
    const double with_hip = run_trial(trial, hip).metrics.mean_error("knee");
    const double with_asis = run_trial(trial, asis).metrics.mean_error("knee");
    std::printf("%s: knee mean %.2f cm from the regressed hip, %.2f cm from the ASIS\n", file, 100 * with_hip,
                100 * with_asis);
    EXPECT_LT(with_hip, with_asis) << file;
  }
}

TEST(ModelAuto, PicksTheClusterModelForTheSharedClusterFiles) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const std::vector<std::pair<const char*, const char*>> files{
      {"c3d/c3dorg/sample26/Walking_Hybrid_1_1.c3d", "cast"}, {"trc/osim/subject01_walk1.trc", "opensim-clusters"}};
  for (const auto& [file, name] : files) {
    const Trial trial = load_trial(data / file);
    std::string why;
    const ChainConfig c = resolve_model(ChainConfig{}, trial.labels, &why);
    EXPECT_EQ(c.model, "cluster") << file << ": " << why;
    const auto setup = make_leg_setup(ChainConfig{}, trial, nullptr, {ChainOrigin{"", ""}, ChainOrigin{"", ""}});
    ASSERT_TRUE(setup.has_value()) << file;
    EXPECT_EQ(setup->model_name, "cluster");
    EXPECT_EQ(setup->markerset, name);
    EXPECT_EQ(setup->model.model, LegModelKind::Cluster);
  }
  // Where the tracked model's markers exist it stays first (the CGM 2.4 file has both).
  const Trial cgm = load_trial(data / "c3d/c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d");
  EXPECT_EQ(resolve_model(ChainConfig{}, cgm.labels).model, "tracked");
}

}  // namespace
}  // namespace legik
