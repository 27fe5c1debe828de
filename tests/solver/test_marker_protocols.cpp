#include "solver/marker_sets.hpp"

#include <fstream>
#include <utility>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/trial.hpp"
#include "solver/leg_model.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

const MarkerProtocol& protocol(const std::string& name) {
  for (const MarkerProtocol& p : marker_protocols()) {
    if (p.name == name) return p;
  }
  throw std::invalid_argument("no protocol " + name);
}

//! landmark -> matched label on one side of `name` against `labels`.
std::string matched(const std::string& name, const std::vector<std::string>& labels, LegSide side,
                    const std::string& landmark) {
  const ProtocolMatch m = match_protocol(protocol(name), labels);
  for (const auto& [l, label] : m.landmarks[leg_index(side)]) {
    if (l == landmark) return label;
  }
  return "(no such landmark)";
}

std::string detected(const std::vector<std::string>& labels) {
  return detect_marker_set(labels, MarkerNeeds::Chain).set.name;
}

TEST(MarkerProtocols, EveryBuiltInPresetIsAFileAndTheOrderIsKept) {
  std::vector<std::string> names;
  for (const MarkerProtocol& p : marker_protocols()) names.push_back(p.name);
  ASSERT_GE(names.size(), 7u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 7),
            (std::vector<std::string>{"plug-in-gait", "optitrack", "rizzoli", "rizzoli-asis", "rizzoli-psis",
                                      "codamotion", "opensim"}));
  for (const MarkerProtocol& p : marker_protocols()) EXPECT_EQ(p.source, p.name + ".json");
}

TEST(MarkerProtocols, PluginGaitLandmarksWithPrefixesAndNumberedKnees) {
  const std::vector<std::string> labels{"Pat:LASI", "Pat:RASI", "Pat:LKNE1", "Pat:RKNE", "Pat:LHEE",
                                        "Pat:RHEE", "Pat:LTOE", "Pat:RTOE", "Pat:LANK"};
  EXPECT_EQ(matched("plug-in-gait", labels, LegSide::Left, "knee_lateral"), "Pat:LKNE1");
  EXPECT_EQ(matched("plug-in-gait", labels, LegSide::Right, "knee_lateral"), "Pat:RKNE");
  EXPECT_EQ(matched("plug-in-gait", labels, LegSide::Right, "ankle_lateral"), "");
  const DetectedMarkerSet d = detect_marker_set(labels, MarkerNeeds::Chain);
  EXPECT_EQ(d.set.name, "plug-in-gait");
  EXPECT_EQ(d.set.legs[0].chain[1], "LKNE1");  // the synonym found, bound once
  EXPECT_EQ(d.set.legs[1].chain[1], "RKNE");
}

TEST(MarkerProtocols, HelenHayes) {
  const std::vector<std::string> labels{"RASI", "LASI", "VSAC", "RKNE", "RANK", "RHEE", "R.TO",
                                        "LKNE", "LANK", "LHEE", "L.TO"};
  EXPECT_EQ(matched("helen-hayes", labels, LegSide::Left, "toe"), "L.TO");
  EXPECT_EQ(detected(labels), "helen-hayes");
}

TEST(MarkerProtocols, BtsDavisLowerCaseSpaced) {
  const std::vector<std::string> labels{"sacrum", "r asis", "l asis", "r knee 1", "l knee 1", "r mall",
                                        "l mall", "r heel", "l heel", "r met", "l met"};
  EXPECT_EQ(matched("bts-davis", labels, LegSide::Right, "knee_lateral"), "r knee 1");
  EXPECT_EQ(matched("bts-davis", labels, LegSide::Left, "ankle_lateral"), "l mall");
  EXPECT_EQ(matched("bts-davis", labels, LegSide::Left, "toe"), "l met");
  EXPECT_EQ(detected(labels), "bts-davis");
}

TEST(MarkerProtocols, IsbQualisys) {
  const std::vector<std::string> labels{"L_IAS", "R_IAS", "L_FLE", "R_FLE", "L_FCC", "R_FCC", "L_FM1", "R_FM1",
                                        "L_FAL", "R_FAL"};
  EXPECT_EQ(matched("isb-qualisys", labels, LegSide::Left, "toe"), "L_FM1");
  EXPECT_EQ(matched("isb-qualisys", labels, LegSide::Right, "heel"), "R_FCC");
  EXPECT_EQ(detected(labels), "isb-qualisys");
}

TEST(MarkerProtocols, FrenchSideSuffix) {
  const std::vector<std::string> labels{"GTG", "GTD", "CDEG", "CDED", "CDIG", "TLNG", "TLND", "MT1G", "MT1D", "MNG"};
  EXPECT_EQ(matched("french", labels, LegSide::Left, "knee_lateral"), "CDEG");
  EXPECT_EQ(matched("french", labels, LegSide::Right, "knee_lateral"), "CDED");
  EXPECT_EQ(matched("french", labels, LegSide::Left, "knee_medial"), "CDIG");
  EXPECT_EQ(matched("french", labels, LegSide::Right, "knee_medial"), "");
  EXPECT_EQ(detected(labels), "french");
}

TEST(MarkerProtocols, MixedCase) {
  const std::vector<std::string> labels{"Lasi", "Rasi", "LKneL", "RKneL", "LHee", "RHee", "LToe2", "RToe2"};
  EXPECT_EQ(matched("mixed-case", labels, LegSide::Left, "knee_lateral"), "LKneL");
  EXPECT_EQ(detected(labels), "mixed-case");
}

TEST(MarkerProtocols, QualisysLongAndSkeletonJoints) {
  const std::vector<std::string> q{"r_asis", "l_asis", "r_knjntln", "l_knjntln", "r_heel", "l_heel", "r_toe", "l_toe"};
  EXPECT_EQ(detected(q), "qualisys-long");
  const std::vector<std::string> s{"Hips", "LeftThigh", "RightThigh", "LeftLeg", "RightLeg", "LeftHeel",
                                   "RightHeel", "LeftToe", "LeftToeEnd", "RightToeEnd"};
  EXPECT_EQ(matched("skeleton-joints", s, LegSide::Left, "toe"), "LeftToeEnd");
  EXPECT_EQ(detected(s), "skeleton-joints");
}

TEST(MarkerProtocols, BadProtocolFilesAreRejectedWithTheReason) {
  EXPECT_THROW((void)parse_marker_protocol("{", "x.json"), std::invalid_argument);
  EXPECT_THROW((void)parse_marker_protocol(R"({"name":"x","side":{"left":"L","right":"R"},"landmarks":{},"chain":["a","b","c","d"]})",
                                           "x.json"),
               std::invalid_argument);
  try {
    (void)parse_marker_protocol(R"({"name":"x","sides":{}})", "x.json");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'sides'"), std::string::npos) << e.what();
  }
}

TEST(MarkerProtocols, UserFileGivenAsMarkerset) {
  const auto path = test::scratch_dir("marker_protocols") / "lab.json";
  std::ofstream(path) << R"({"name": "lab", "side": {"left": "SX", "right": "DX"},
    "landmarks": {"asis": ["{s}_ASIS"], "knee": ["{s}_KNEE"], "heel": ["{s}_HEEL"], "toe": ["{s}_TOE"]},
    "chain": ["asis", "knee", "heel", "toe"]})";
  const LegMarkerSet& set = marker_set_preset(path.string());
  EXPECT_EQ(set.name, "lab");
  const std::vector<std::string> labels{"SX_ASIS", "DX_ASIS", "SX_KNEE", "DX_KNEE", "SX_HEEL", "DX_HEEL", "SX_TOE", "DX_TOE"};
  const ResolvedMarkerSet r = resolve_marker_set(set, labels, MarkerNeeds::Chain);
  EXPECT_EQ(r.legs[0].chain, (std::vector<std::size_t>{0, 2, 4, 6}));
  EXPECT_EQ(r.legs[1].chain, (std::vector<std::size_t>{1, 3, 5, 7}));
  EXPECT_THROW((void)marker_set_preset("/nonexistent/lab.json"), std::invalid_argument);
}

TEST(MarkerProtocols, PartialSetErrorNamesClosestProtocolAndGivesAJointsLine) {
  // Plug-in Gait without toes (without heels it runs the heel-less chain): the closest protocol,
  // what it lacks, a ready line ("?" where no protocol found the landmark).
  const std::vector<std::string> labels{"LASI", "RASI", "LKNE", "RKNE", "LANK", "RANK", "LHEE", "RHEE"};
  try {
    (void)detect_marker_set(labels, MarkerNeeds::Chain);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no marker-set preset matches the labels"), std::string::npos) << what;
    EXPECT_NE(what.find("Closest protocol: 'plug-in-gait' (6 of 8 chain landmarks)"), std::string::npos) << what;
    EXPECT_NE(what.find("lacks left toe (LTOE), right toe (RTOE)"), std::string::npos) << what;
    EXPECT_NE(what.find("left: asis=LASI knee_lateral=LKNE ankle_lateral=LANK heel=LHEE"), std::string::npos) << what;
    EXPECT_NE(what.find("--joints-left='{LASI;LKNE;LHEE;?}' --joints-right='{RASI;RKNE;RHEE;?}'"),
              std::string::npos)
        << what;
  }
}

TEST(MarkerProtocols, WrongSetErrorHasQuestionMarksWhereNothingMatched) {
  const std::vector<std::string> labels{"Foot_Marker1", "Knee_Marker1"};
  try {
    (void)detect_marker_set(labels, MarkerNeeds::Chain);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("left: none; right: none"), std::string::npos) << what;
    EXPECT_NE(what.find("--joints-left='{?;?;?;?}'"), std::string::npos) << what;
  }
}

//! Every shared gait file of the leaderboard (docs/leaderboard.md) and the marker set the matcher
//! picks for its thesis chain; "" = none (its error must name why). Helen Hayes files whose heel
//! chain is Plug-in Gait's (LASI LKNE LHEE LTOE) get plug-in-gait, the first in protocol order;
//! the tracked model picks helen-hayes there for its foot cluster.
const std::vector<std::pair<std::string, std::string>>& shared_file_picks() {
  static const std::vector<std::pair<std::string, std::string>> picks{
      {"c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d", "plug-in-gait"},
      {"c3d/btk/PiG/PiG_Motion3_FF.c3d", "plug-in-gait"},
      {"c3d/btk/others/561xxa01_anonym.C3D", "bts-davis-no-heel"},
      {"c3d/btk/others/FunctionalWalk.c3d", "plug-in-gait"},
      {"c3d/btk/others/Gait.c3d", "plug-in-gait"},
      {"c3d/bzoo/HC002D06.c3d", "plug-in-gait"},
      {"c3d/bzoo/HC036A10.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample00/Gait with EMG.c3d", "opensim"},
      {"c3d/c3dorg/sample00/Walk1.c3d", "helen-hayes"},
      {"c3d/c3dorg/sample00/codamotion_gaitwands_19970212.c3d", "codamotion"},
      {"c3d/c3dorg/sample00/codamotion_gaitwands_20150204.c3d", "codamotion"},
      {"c3d/c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample03/gait-pig-nz.c3d", "plug-in-gait-no-heel"},
      {"c3d/c3dorg/sample03/gait-pig.c3d", "plug-in-gait-no-heel"},
      {"c3d/c3dorg/sample03/gait-raw.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample04/sub_labels.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample06/newwalk.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample09/PlugInC3D.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample09/VER4C3D.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample10/TYPE-2a.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample10/TYPE-3.c3d", "helen-hayes"},
      {"c3d/c3dorg/sample10/TYPE-4a.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample11/2198928.c3d", "plug-in-gait-no-heel"},
      {"c3d/c3dorg/sample14/sample14.c3d", "plug-in-gait-no-heel"},
      {"c3d/c3dorg/sample23/Vicon_analysis.c3d", "plug-in-gait-no-heel"},
      {"c3d/c3dorg/sample25/analogfpscale04.c3d", "plug-in-gait"},
      {"c3d/c3dorg/sample26/Capture0002.c3d", "qualisys-long"},
      {"c3d/c3dorg/sample26/Walking_Hybrid_1_1.c3d", ""},
      {"c3d/c3dorg/sample28/dynamic.C3D", "bts-davis-no-heel"},
      {"c3d/c3dorg/sample30/marche281.c3d", "french"},
      {"c3d/ezc3d/BTS.c3d", "bts-davis"},
      {"c3d/gaitalytics/test_small.c3d", "plug-in-gait"},
      {"c3d/ktk/many_analogs.c3d", "skeleton-joints"},
      {"c3d/osim/walking2.c3d", "opensim"},
      {"c3d/pycgm/Movement_trial.c3d", "plug-in-gait"},
      {"trc/btk/Gait.trc", "codamotion"},
      {"trc/osim/subject01_walk1.trc", ""},
      {"trc/osim/motion_capture_walk.trc", "codamotion"},
  };
  return picks;
}

TEST(MarkerProtocols, PicksTheRightProtocolForEverySharedFileThatHasOne) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  for (const auto& [file, expected] : shared_file_picks()) {
    const Trial trial = load_trial(data / file);
    if (expected.empty()) {
      try {
        (void)detect_marker_set(trial.labels, MarkerNeeds::Chain);
        ADD_FAILURE() << file << ": expected no marker set";
      } catch (const std::invalid_argument& e) {
        // Both are segment-cluster files: the error says so and names the protocol that solves them
        // with the cluster model, which the matcher ranks first.
        EXPECT_NE(std::string(e.what()).find("segment-cluster leg model solves them"), std::string::npos)
            << file << ": " << e.what();
        const std::string cluster = file.find("subject01") != std::string::npos ? "opensim-clusters" : "cast";
        EXPECT_EQ(detect_marker_set(trial.labels, MarkerNeeds::Cluster).set.name, cluster) << file;
        EXPECT_EQ(match_protocols(trial.labels).front().protocol->name, cluster) << file;
      }
      continue;
    }
    EXPECT_EQ(detect_marker_set(trial.labels, MarkerNeeds::Chain).set.name, expected) << file;
  }
}

TEST(MarkerProtocols, MatchingRunsAtSetupNeverPerFrame) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial trial = load_trial(data / "c3d/ezc3d/BTS.c3d");
  const std::size_t before = protocol_match_runs();
  LegTracker tracker(LegModelConfig{}, trial.labels);
  const std::size_t after_setup = protocol_match_runs();
  EXPECT_GE(after_setup, before + 1);
  FrameResult out;
  for (std::size_t k = 0; k < trial.frame_count; ++k) tracker.solve(trial.frame(k), out);
  EXPECT_EQ(protocol_match_runs(), after_setup);
}

}  // namespace
}  // namespace legik
