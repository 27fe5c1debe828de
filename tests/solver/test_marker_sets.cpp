#include "solver/marker_sets.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace legik {
namespace {

std::vector<std::string> pig_labels(const std::string& prefix = "") {
  std::vector<std::string> out;
  for (const char* l : {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "LANK", "LHEE", "LTOE", "RKNE",
                        "RANK", "RHEE", "RTOE"}) {
    out.push_back(prefix + l);
  }
  return out;
}

TEST(MarkerSets, NormalizeDropsSubjectPrefixCaseAndPunctuation) {
  EXPECT_EQ(normalize_label("Subject:L.ASIS"), "lasis");
  EXPECT_EQ(normalize_label("r_knee-1 x"), "rknee1x");
  EXPECT_EQ(normalize_label("A:B:LTOE"), "ltoe");
}

TEST(MarkerSets, DetectsPluginGaitAndSaysSo) {
  const auto labels = pig_labels();
  const DetectedMarkerSet d = detect_marker_set(labels, MarkerNeeds::Tracked);
  EXPECT_EQ(d.set.name, "plug-in-gait");
  EXPECT_NE(d.reason.find("plug-in-gait"), std::string::npos);
  const ResolvedMarkerSet r = resolve_marker_set(d.set, labels, MarkerNeeds::Tracked);
  EXPECT_EQ(r.legs[0].chain, (std::vector<std::size_t>{0, 4, 6, 7}));
  EXPECT_EQ(r.legs[1].chain, (std::vector<std::size_t>{1, 8, 10, 11}));
  EXPECT_EQ(r.legs[0].foot, (std::vector<std::size_t>{6, 7, 5}));
  EXPECT_EQ(r.legs[1].knee, 8u);
  EXPECT_EQ(r.pelvis, (std::vector<std::size_t>{0, 1, 2, 3}));  // SACR absent: dropped
}

TEST(MarkerSets, DetectsPrefixedAndLowercaseLabels) {
  auto labels = pig_labels("Subject01:");
  EXPECT_EQ(detect_marker_set(labels, MarkerNeeds::Chain).set.name, "plug-in-gait");
  for (auto& l : labels) l = normalize_label(l);
  EXPECT_EQ(detect_marker_set(labels, MarkerNeeds::Chain).set.name, "plug-in-gait");
}

TEST(MarkerSets, DetectsOptiTrackCodamotionRizzoliAndOpenSim) {
  const std::vector<std::string> opti{"WaistLFront", "WaistRFront", "LKneeOut", "RKneeOut",
                                      "LHeel",       "RHeel",       "LToeTip",  "RToeTip"};
  EXPECT_EQ(detect_marker_set(opti, MarkerNeeds::Chain).set.name, "optitrack");
  const std::vector<std::string> coda{"L.ASIS", "R.ASIS", "L.Knee", "R.Knee",
                                      "L.Heel", "R.Heel", "L.Toe",  "R.Toe"};
  EXPECT_EQ(detect_marker_set(coda, MarkerNeeds::Chain).set.name, "codamotion");
  const std::vector<std::string> rizzoli{"LGT", "RGT", "LLE", "RLE", "LCA", "RCA", "LFM", "RFM"};
  EXPECT_EQ(detect_marker_set(rizzoli, MarkerNeeds::Chain).set.name, "rizzoli");
  const std::vector<std::string> osim{"LASI", "RASI", "LLFC", "RLFC", "LCAL", "RCAL", "LMT2", "RMT2"};
  EXPECT_EQ(detect_marker_set(osim, MarkerNeeds::Chain).set.name, "opensim");
}

TEST(MarkerSets, RizzoliFiveMarkerChainHasARoot) {
  const LegMarkerSet& s = marker_set_preset("rizzoli-psis");
  EXPECT_EQ(s.legs[0].chain, (std::vector<std::string>{"LPSIS", "LGT", "LLE", "LCA", "LFM"}));
  EXPECT_EQ(s.legs[0].roles.front(), "root");
  EXPECT_EQ(s.legs[1].chain.front(), "RPSIS");
}

TEST(MarkerSets, NoPresetMatchListsWhatIsMissing) {
  const std::vector<std::string> labels{"Foot_Marker1", "Knee_Marker1"};
  try {
    (void)detect_marker_set(labels, MarkerNeeds::Chain);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("plug-in-gait: no LASI"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)marker_set_preset("vicon"), std::invalid_argument);
}

TEST(MarkerSets, ExplicitChainsByLabelOrIndex) {
  const auto labels = pig_labels();
  const LegMarkerSet s = explicit_marker_set("LASI;LKNE;LHEE;LTOE", "1, 8, 10, 11");
  EXPECT_EQ(s.legs[0].roles, (std::vector<std::string>{"origin", "knee", "heel", "toe"}));
  const ResolvedMarkerSet r = resolve_marker_set(s, labels, MarkerNeeds::Chain);
  EXPECT_EQ(r.legs[0].chain, (std::vector<std::size_t>{0, 4, 6, 7}));
  EXPECT_EQ(r.legs[1].chain, (std::vector<std::size_t>{1, 8, 10, 11}));
  EXPECT_THROW((void)explicit_marker_set("LASI;LTOE", "RASI;RKNE;RTOE"), std::invalid_argument);
  EXPECT_THROW((void)explicit_marker_set("LASI;;LTOE", "RASI;RKNE;RTOE"), std::invalid_argument);
  const LegMarkerSet bad = explicit_marker_set("0;4;99", "1;8;11");
  try {
    (void)resolve_marker_set(bad, labels, MarkerNeeds::Chain);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'99'"), std::string::npos) << e.what();
  }
}

TEST(MarkerSets, TrackedNeedsFootAndPelvis) {
  const LegMarkerSet s = explicit_marker_set("LASI;LKNE;LHEE;LTOE", "RASI;RKNE;RHEE;RTOE");
  EXPECT_THROW((void)resolve_marker_set(s, pig_labels(), MarkerNeeds::Tracked),
               std::invalid_argument);
  std::vector<std::string> two_pelvis{"LASI", "RASI", "LKNE", "LANK", "LHEE", "LTOE",
                                      "RKNE", "RANK", "RHEE", "RTOE"};
  EXPECT_THROW((void)resolve_marker_set(marker_set_preset("plug-in-gait"), two_pelvis,
                                        MarkerNeeds::Tracked),
               std::invalid_argument);
}

}  // namespace
}  // namespace legik
