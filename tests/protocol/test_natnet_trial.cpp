#include "protocol/natnet_trial.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace legik::natnet {
namespace {

Trial two_marker_trial() {
  Trial t;
  t.source = "t.c3d";
  t.labels = {"LHEE", "RHEE"};
  t.rate = 100;
  t.frame_count = 2;
  t.markers = {{1, 2, 3}, Marker::missing(), {4, 5, 6}, {7, 8, 9}};
  return t;
}

TEST(NatNetTrial, ModelDefHasOneMarkerSetWithTheLabels) {
  const ModelDef m = trial_model_def(two_marker_trial(), "walk");
  ASSERT_EQ(m.descriptions.size(), 1U);
  const auto& set = std::get<MarkerSetDesc>(m.descriptions[0]);
  EXPECT_EQ(set.name, "walk");
  EXPECT_EQ(set.markers, (std::vector<std::string>{"LHEE", "RHEE"}));
}

TEST(NatNetTrial, FrameKeepsSlotsAndLabelsOnlyValidMarkers) {
  Frame f;
  f.rigid_bodies.resize(3);  // stale content from a previous use is cleared
  trial_frame(two_marker_trial(), 0, "walk", AxisConversion::None, f);
  ASSERT_EQ(f.marker_sets.size(), 1U);
  ASSERT_EQ(f.marker_sets[0].markers.size(), 2U);
  EXPECT_EQ(f.marker_sets[0].markers[0], (Vec3f{1, 2, 3}));
  EXPECT_TRUE(std::isnan(f.marker_sets[0].markers[1].x));
  ASSERT_EQ(f.labeled_markers.size(), 1U);
  EXPECT_EQ(f.labeled_markers[0].model_id(), 1U);
  EXPECT_EQ(f.labeled_markers[0].marker_id(), 1U);
  EXPECT_TRUE(f.rigid_bodies.empty());
  trial_frame(two_marker_trial(), 1, "walk", AxisConversion::None, f);
  ASSERT_EQ(f.labeled_markers.size(), 2U);
  EXPECT_EQ(f.labeled_markers[1].marker_id(), 2U);
  EXPECT_EQ(f.labeled_markers[1].pos, (Vec3f{7, 8, 9}));
}

TEST(NatNetTrial, UpAxisConversionsAreRightHandedQuarterTurns) {
  const Marker m{1, 2, 3};
  EXPECT_EQ(convert_axes(m, AxisConversion::None), (Vec3f{1, 2, 3}));
  EXPECT_EQ(convert_axes(m, AxisConversion::ZUpToYUp), (Vec3f{1, 3, -2}));  // file up (z) → y
  EXPECT_EQ(convert_axes(m, AxisConversion::YUpToZUp), (Vec3f{1, -3, 2}));  // file up (y) → z
  const Marker up_z{0, 0, 1};
  EXPECT_EQ(convert_axes(up_z, AxisConversion::ZUpToYUp), (Vec3f{0, 1, 0}));
  const Marker up_y{0, 1, 0};
  EXPECT_EQ(convert_axes(up_y, AxisConversion::YUpToZUp), (Vec3f{0, 0, 1}));
}

}  // namespace
}  // namespace legik::natnet
