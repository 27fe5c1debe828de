// The segment-cluster leg model (issue 15 part 2): SCoRE / SARA on known motions, the cluster
// protocols (labels in, clusters out), the matcher and --model auto on the two shared cluster
// files, the functional centres against the synthetic trial's true centres and against pyCGM2's
// CGM 2.4 centres (a reference, not truth), and the model's own consistency on the shared files.
// The figures are in docs/accuracy.md ("Segment-cluster model"); the bounds are those measured
// plus a small margin.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/chain_config.hpp"
#include "config/leg_setup.hpp"
#include "solver/functional_joints.hpp"
#include "solver/marker_sets.hpp"
#include "solver/metrics.hpp"
#include "solver/synthetic_trial.hpp"
#include "solver/trial_runner.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

Mat3 rotation(const Vec3& axis_angle) {
  const double a = axis_angle.norm();
  if (a < 1e-12) return Mat3::Identity();
  return Eigen::AngleAxisd(a, axis_angle / a).toRotationMatrix();
}

//! Poses of two segments joined at `centre_a` (in a) = `centre_b` (in b), b turning relative to a
//! by `relative(f)`, a moving freely.
template <typename Relative>
void joined_poses(const Vec3& centre_a, const Vec3& centre_b, Relative relative, std::vector<RigidPose>& a,
                  std::vector<RigidPose>& b) {
  for (int f = 0; f < 200; ++f) {
    RigidPose pa;
    pa.rotation = rotation(Vec3(0.1 * std::sin(0.05 * f), 0.2 * std::cos(0.03 * f), 0.05 * f / 200.0));
    pa.translation = Vec3(0.01 * f, 0.2, 1.0);
    RigidPose pb;
    pb.rotation = pa.rotation * relative(f);
    // pb maps centre_b onto the same world point as pa maps centre_a.
    pb.translation = pa.to_world(centre_a) - pb.rotation * centre_b;
    a.push_back(pa);
    b.push_back(pb);
  }
}

TEST(FunctionalJoints, ScoreRecoversABallJointCentre) {
  const Vec3 ca(0.08, -0.02, -0.10), cb(0.01, 0.0, 0.20);
  std::vector<RigidPose> a, b;
  joined_poses(ca, cb, [](int f) { return rotation(Vec3(0.6 * std::sin(0.07 * f), 0.3 * std::cos(0.05 * f), 0.2 * std::sin(0.11 * f))); }, a, b);
  const FunctionalJoint j = fit_score(a, b);
  EXPECT_NEAR((j.in_a - ca).norm(), 0.0, 1e-9);
  EXPECT_NEAR((j.in_b - cb).norm(), 0.0, 1e-9);
  EXPECT_GT(j.excitation_ball, 0.1);
  EXPECT_LT(j.rms_residual, 1e-9);
}

TEST(FunctionalJoints, SaraRecoversAHingeAxisAndScoreSeesItIllConditioned) {
  const Vec3 ca(0.0, 0.05, -0.20), cb(0.0, 0.05, 0.18);
  const Vec3 axis = Vec3(0.1, 1.0, 0.05).normalized();  // in a's frame (= b's at zero flexion)
  std::vector<RigidPose> a, b;
  joined_poses(ca, cb, [&](int f) { return rotation(axis * (0.6 + 0.5 * std::sin(0.06 * f))); }, a, b);
  const FunctionalJoint score = fit_score(a, b);
  EXPECT_LT(score.excitation_ball, 1e-6);  // a hinge: the centre is free along the axis
  const FunctionalJoint sara = fit_sara(a, b);
  EXPECT_GT(sara.excitation_hinge, 0.1);
  EXPECT_NEAR(std::abs(sara.axis_a.dot(axis)), 1.0, 1e-9);
  // The point found lies on the axis through ca, and is the same world point in both frames.
  const Vec3 off = sara.in_a - ca;
  EXPECT_NEAR((off - off.dot(axis) * axis).norm(), 0.0, 1e-9);
  EXPECT_LT(sara.rms_residual, 1e-9);
  EXPECT_THROW((void)fit_score(std::vector<RigidPose>(5), std::vector<RigidPose>(5)), std::invalid_argument);
}

const MarkerProtocol& protocol(const std::string& name) {
  for (const MarkerProtocol& p : marker_protocols()) {
    if (p.name == name) return p;
  }
  throw std::invalid_argument("no protocol " + name);
}

std::vector<std::string> labels_of(const ResolvedLeg& leg, const std::vector<std::size_t>& idx,
                                   const std::vector<std::string>& labels) {
  (void)leg;
  std::vector<std::string> out;
  for (std::size_t i : idx) out.push_back(labels[i]);
  return out;
}

//! Resolves `labels` with protocol `name` for the cluster model; checks the left leg's clusters.
void expect_clusters(const std::string& name, const std::vector<std::string>& labels,
                     const std::vector<std::string>& thigh, const std::vector<std::string>& shank,
                     const std::vector<std::string>& foot) {
  SCOPED_TRACE(name);
  const ResolvedMarkerSet r = resolve_marker_set(marker_set_preset(name), labels, MarkerNeeds::Cluster);
  EXPECT_EQ(labels_of(r.legs[0], r.legs[0].thigh, labels), thigh);
  EXPECT_EQ(labels_of(r.legs[0], r.legs[0].shank, labels), shank);
  EXPECT_EQ(labels_of(r.legs[0], r.legs[0].foot_cluster, labels), foot);
  EXPECT_GE(r.pelvis.size(), 3u);
  EXPECT_TRUE(match_protocol(protocol(name), labels).missing_cluster.empty());
  EXPECT_EQ(detect_marker_set(labels, MarkerNeeds::Cluster).set.name, name);
  // A cluster protocol has no thesis chain: never picked for the thesis model.
  EXPECT_THROW((void)resolve_marker_set(marker_set_preset(name), labels, MarkerNeeds::Chain), std::invalid_argument);
}

std::vector<std::string> both_sides(const std::vector<std::string>& pelvis, const std::vector<std::string>& leg,
                                    const std::string& left, const std::string& right) {
  std::vector<std::string> out = pelvis;
  for (const std::string* side : {&left, &right}) {
    for (const std::string& l : leg) {
      std::string s = l;
      s.replace(s.find("{s}"), 3, *side);
      out.push_back(s);
    }
  }
  return out;
}

TEST(ClusterProtocols, CastLabels) {
  const auto labels = both_sides({"R_ASIS", "L_ASIS", "SACRUM"},
                                 {"{s}THIGH_1", "{s}THIGH_2", "{s}THIGH_3", "{s}THIGH_4", "{s}SHANK_1", "{s}SHANK_2",
                                  "{s}SHANK_3", "{s}SHANK_4", "{s}HEEL", "{s}MT_1", "{s}MT_5"},
                                 "L_", "R_");
  expect_clusters("cast", labels, {"L_THIGH_1", "L_THIGH_2", "L_THIGH_3", "L_THIGH_4"},
                  {"L_SHANK_1", "L_SHANK_2", "L_SHANK_3", "L_SHANK_4"}, {"L_MT_1", "L_HEEL", "L_MT_5"});
  // One thigh marker lost: three remain, still a cluster; two lost: not.
  std::vector<std::string> three = labels;
  std::erase(three, "L_THIGH_2");
  EXPECT_EQ(resolve_marker_set(marker_set_preset("cast"), three, MarkerNeeds::Cluster).legs[0].thigh.size(), 3u);
  std::erase(three, "L_THIGH_3");
  try {
    (void)resolve_marker_set(marker_set_preset("cast"), three, MarkerNeeds::Cluster);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("left thigh cluster"), std::string::npos) << e.what();
  }
}

TEST(ClusterProtocols, OpenSimTutorialLabels) {
  const auto labels = both_sides({"R.ASIS", "L.ASIS", "V.Sacral"},
                                 {"{s}Thigh.Upper", "{s}Thigh.Front", "{s}Thigh.Rear", "{s}Shank.Upper", "{s}Shank.Front",
                                  "{s}Shank.Rear", "{s}Heel", "{s}Midfoot.Sup", "{s}Midfoot.Lat", "{s}Toe.Tip"},
                                 "L.", "R.");
  expect_clusters("opensim-clusters", labels, {"L.Thigh.Upper", "L.Thigh.Front", "L.Thigh.Rear"},
                  {"L.Shank.Upper", "L.Shank.Front", "L.Shank.Rear"},
                  {"L.Toe.Tip", "L.Heel", "L.Midfoot.Sup", "L.Midfoot.Lat"});
}

TEST(ClusterProtocols, MotiveSkeletonLabels) {
  // No shared Motive skeleton recording: the labels as Motive names them (Skeleton_ + marker).
  const auto labels = both_sides({"Skeleton_WaistLFront", "Skeleton_WaistRFront", "Skeleton_WaistLBack", "Skeleton_WaistRBack"},
                                 {"Skeleton_{s}Thigh1", "Skeleton_{s}Thigh2", "Skeleton_{s}Thigh3", "Skeleton_{s}Shin1",
                                  "Skeleton_{s}Shin2", "Skeleton_{s}Shin3", "Skeleton_{s}Heel", "Skeleton_{s}ToeTip",
                                  "Skeleton_{s}ToeOut", "Skeleton_{s}ToeIn"},
                                 "L", "R");
  expect_clusters("motive-skeleton", labels, {"Skeleton_LThigh1", "Skeleton_LThigh2", "Skeleton_LThigh3"},
                  {"Skeleton_LShin1", "Skeleton_LShin2", "Skeleton_LShin3"},
                  {"Skeleton_LToeTip", "Skeleton_LHeel", "Skeleton_LToeOut", "Skeleton_LToeIn"});
  // The skeleton name as a Motive subject prefix ("Skeleton:LThigh1") matches the same file.
  std::vector<std::string> prefixed;
  for (std::string l : labels) prefixed.push_back(l.replace(0, 9, "Skeleton:"));
  EXPECT_EQ(detect_marker_set(prefixed, MarkerNeeds::Cluster).set.name, "motive-skeleton");
}

TEST(ClusterProtocols, Cgm2ClusterLabels) {
  const auto labels = both_sides({"LASI", "RASI", "LPSI", "RPSI"},
                                 {"{s}THI", "{s}THAP", "{s}THAD", "{s}KNE", "{s}TIB", "{s}TIAP", "{s}TIAD", "{s}ANK",
                                  "{s}HEE", "{s}TOE", "{s}FMH", "{s}VMH"},
                                 "L", "R");
  expect_clusters("cgm2-clusters", labels, {"LTHI", "LTHAP", "LTHAD"}, {"LTIB", "LTIAP", "LTIAD"},
                  {"LTOE", "LHEE", "LFMH", "LVMH"});
  // With knee and ankle markers the tracked model comes first: cluster only when asked for.
  std::string why;
  EXPECT_EQ(resolve_model(ChainConfig{}, labels, &why).model, "tracked") << why;
}

TEST(ClusterProtocols, AProtocolWithoutChainOrClustersIsRejected) {
  EXPECT_THROW((void)parse_marker_protocol(R"({"name": "x", "side": {"left": "L", "right": "R"}, "landmarks": {}})", "x.json"),
               std::invalid_argument);
  EXPECT_THROW((void)parse_marker_protocol(R"({"name": "x", "side": {"left": "L", "right": "R"}, "landmarks": {},
                 "thigh_cluster": ["{s}T1", "{s}T2"], "shank_cluster": ["{s}S1", "{s}S2", "{s}S3"],
                 "foot_cluster": ["{s}F1", "{s}F2", "{s}F3"]})", "x.json"),
               std::invalid_argument);
}

//! |joint - reference point| over the evaluated frames where the leg was solved and the point seen.
ErrorStats joint_error(const TrialRun& run, const Trial& trial, std::size_t leg, std::size_t joint,
                       const std::string& label) {
  const std::size_t p = *trial.find(label);
  std::vector<double> d;
  for (std::size_t f = run.metrics.first_evaluated_frame; f < run.frames.size(); ++f) {
    const LegResult& r = run.frames[f].legs[leg];
    const Marker m = trial.frame(f)[p];
    if (r.status == SolveStatus::InvalidInput || !m.valid()) continue;
    d.push_back((r.joints[joint] - to_vec(m)).norm());
  }
  return compute_stats(d);
}

struct JointBound {
  const char* joint;
  std::size_t index;
  double mean_cm, p95_cm, max_cm;
};

//! Prints mean / p95 / max (cm) per joint and side and checks them against `bounds`.
void check_centres(const char* what, const TrialRun& run, const Trial& trial,
                   const std::vector<std::pair<std::string, std::string>>& labels,  // per joint: left, right
                   const std::vector<JointBound>& bounds) {
  for (std::size_t j = 0; j < bounds.size(); ++j) {
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const ErrorStats s = joint_error(run, trial, leg, bounds[j].index, leg == 0 ? labels[j].first : labels[j].second);
      std::printf("| %s | %s %s | %.2f / %.2f / %.2f | %zu |\n", what, leg == 0 ? "left" : "right", bounds[j].joint,
                  100 * s.mean, 100 * s.p95, 100 * s.max, s.count);
      EXPECT_GT(s.count, 0u) << what << " " << bounds[j].joint;
      EXPECT_LT(100 * s.mean, bounds[j].mean_cm) << what << " " << bounds[j].joint << " leg " << leg;
      EXPECT_LT(100 * s.p95, bounds[j].p95_cm) << what << " " << bounds[j].joint << " leg " << leg;
      EXPECT_LT(100 * s.max, bounds[j].max_cm) << what << " " << bounds[j].joint << " leg " << leg;
    }
  }
}

TEST(ClusterModel, FunctionalCentresOnTheSyntheticTrialAgainstTruth) {
  SynthOptions o;
  o.marker_set = MarkerSet::CastClusters;
  o.seconds = 10.0;
  o.noise_mm = 1.0;
  const Trial trial = make_synthetic_trial(o);
  LegModelConfig config;
  config.model = LegModelKind::Cluster;
  const TrialRun run = run_trial(trial, config);
  std::printf("calibration: %s\n", run.calibration.note.c_str());
  EXPECT_EQ(run.marker_set.find("marker set 'cast'"), 0u) << run.marker_set;
  // The walking window moves the hip too little for SCoRE: regression hip; the ankle is a hinge.
  EXPECT_NE(run.calibration.note.find("left hip: regression"), std::string::npos) << run.calibration.note;
  EXPECT_NE(run.calibration.note.find("ankle: SARA axis"), std::string::npos) << run.calibration.note;
  EXPECT_LE(run.metrics.max_segment_deviation(), 1e-9);
  const std::vector<std::pair<std::string, std::string>> truth{{"LHJC", "RHJC"}, {"LKJC", "RKJC"}, {"LAJC", "RAJC"}};
  check_centres("synthetic cast walk, 1 mm noise", run, trial, truth,
                {{"hip", 0, 0.7, 0.85, 0.95}, {"knee", 1, 0.9, 1.2, 1.3},
                 {"ankle", 2, 1.9, 2.1, 2.3}});
  // SCoRE forced on the same window (no excitation floor): the functional hip, against truth.
  config.cluster.hip_min_excitation = 0.0;
  const TrialRun score = run_trial(trial, config);
  std::printf("calibration: %s\n", score.calibration.note.c_str());
  EXPECT_NE(score.calibration.note.find("left hip: SCoRE"), std::string::npos) << score.calibration.note;
  check_centres("synthetic cast walk, 1 mm noise, SCoRE hip", score, trial, truth,
                {{"hip", 0, 1.3, 1.45, 1.6}, {"knee", 1, 1.85, 2.1, 2.25},
                 {"ankle", 2, 2.45, 2.65, 2.85}});
}

struct ConsistencyTarget {
  const char* file;
  double hip_mean_cm, knee_mean_cm, ankle_mean_cm;  //!< both legs' worst mean, measured + margin
};

TEST(ClusterModel, ConsistencyOnTheSharedClusterFiles) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const std::vector<ConsistencyTarget> targets{
      {"c3d/c3dorg/sample26/Walking_Hybrid_1_1.c3d", 1.6, 1.7, 1.5},
      {"trc/osim/subject01_walk1.trc", 1.4, 1.1, 0.6},
  };
  for (const ConsistencyTarget& t : targets) {
    const Trial trial = load_trial(data / t.file);
    LegModelConfig config;
    config.model = LegModelKind::Cluster;
    for (const std::string algorithm : {"fabrik", "analytic"}) {
      config.algorithm = algorithm;
      const TrialRun run = run_trial(trial, config);
      const TrialMetrics& m = run.metrics;
      std::printf("| %s | %s | hip %.2f / %.2f / %.2f | knee %.2f / %.2f / %.2f | knee_shank %.2f / %.2f / %.2f | "
                  "ankle %.2f / %.2f / %.2f | ankle_foot %.2f / %.2f / %.2f | %zu evaluated |\n",
                  t.file, algorithm.c_str(), 100 * m.mean_error("hip"), 100 * m.p95_error("hip"), 100 * m.max_error("hip"),
                  100 * m.mean_error("knee"), 100 * m.p95_error("knee"), 100 * m.max_error("knee"),
                  100 * m.mean_error("knee_shank"), 100 * m.p95_error("knee_shank"), 100 * m.max_error("knee_shank"),
                  100 * m.mean_error("ankle"), 100 * m.p95_error("ankle"), 100 * m.max_error("ankle"),
                  100 * m.mean_error("ankle_foot"), 100 * m.p95_error("ankle_foot"), 100 * m.max_error("ankle_foot"),
                  m.frames_evaluated);
      std::printf("  calibration: %s\n", run.calibration.note.c_str());
      EXPECT_LT(100 * m.mean_error("hip"), t.hip_mean_cm) << t.file;
      EXPECT_LT(100 * m.mean_error("knee"), t.knee_mean_cm) << t.file;
      EXPECT_LT(100 * m.mean_error("knee_shank"), t.knee_mean_cm) << t.file;
      EXPECT_LT(100 * m.mean_error("ankle"), t.ankle_mean_cm) << t.file;
      EXPECT_LE(m.max_segment_deviation(), 1e-9) << t.file;
    }
  }
}

TEST(ClusterModel, CentresAgainstPyCgm2OnTheCgm24WalkingTrial) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial trial = load_trial(data / "c3d/c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d");
  LegModelConfig config;
  config.model = LegModelKind::Cluster;
  config.marker_set = "cgm2-clusters";  // thigh and shank clusters only: LKNE / LANK are not used
  const TrialRun run = run_trial(trial, config);
  std::printf("calibration: %s\n", run.calibration.note.c_str());
  check_centres("pyCGM2 CGM2.4 Walking01 (reference: pyCGM2's own centres)", run, trial,
                {{"LHJC_CGM_2.4", "RHJC_CGM_2.4"}, {"LKJC_CGM_2.4", "RKJC_CGM_2.4"}, {"LAJC_CGM_2.4", "RAJC_CGM_2.4"}},
                {{"hip", 0, 2.0, 2.2, 2.3}, {"knee", 1, 2.0, 2.65, 2.9}, {"ankle", 2, 1.95, 2.3, 2.4}});
}

}  // namespace
}  // namespace legik
