#include "protocol/natnet_trial.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "protocol/subjects.hpp"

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

//! Two subjects as `legik combine` writes them: A (LHEE, RHEE) then B (LHEE, RHEE) 1 m along x.
Trial two_subject_trial() {
  const Trial one = two_marker_trial();
  const std::vector<SubjectPart> parts{{&one, "A"}, {&one, "B", Marker{1, 0, 0}}};
  return combine_subjects(parts);
}

TEST(NatNetTrial, NamedSubjectsBecomeOneMarkerSetEachWithUnprefixedNames) {
  const auto sets = subject_marker_sets(two_subject_trial());
  ASSERT_EQ(sets.size(), 2U);
  EXPECT_EQ(sets[0].name, "A");
  EXPECT_EQ(sets[1].name, "B");
  EXPECT_EQ(sets[1].markers, (std::vector<std::string>{"LHEE", "RHEE"}));
  EXPECT_EQ(sets[1].points, (std::vector<std::size_t>{2, 3}));
  EXPECT_TRUE(subject_marker_sets(two_marker_trial()).empty()) << "no named subject: no sets";
}

TEST(NatNetTrial, SubjectModelDefListsThePresentSetsThenAll) {
  const auto sets = subject_marker_sets(two_subject_trial());
  const std::vector<SetState> both{SetState::Visible, SetState::Occluded};
  const ModelDef m = subject_model_def(sets, both);
  ASSERT_EQ(m.descriptions.size(), 3U);
  EXPECT_EQ(std::get<MarkerSetDesc>(m.descriptions[0]).name, "A");
  EXPECT_EQ(std::get<MarkerSetDesc>(m.descriptions[1]).name, "B");
  const auto& all = std::get<MarkerSetDesc>(m.descriptions[2]);
  EXPECT_EQ(all.name, "all");
  EXPECT_EQ(all.markers, (std::vector<std::string>{"A_LHEE", "A_RHEE", "B_LHEE", "B_RHEE"}));
  const std::vector<SetState> a_absent{SetState::Absent, SetState::Visible};
  const ModelDef later = subject_model_def(sets, a_absent);
  ASSERT_EQ(later.descriptions.size(), 2U);
  EXPECT_EQ(std::get<MarkerSetDesc>(later.descriptions[0]).name, "B");
  EXPECT_EQ(std::get<MarkerSetDesc>(later.descriptions[1]).markers,
            (std::vector<std::string>{"B_LHEE", "B_RHEE"}));
}

TEST(NatNetTrial, SubjectFrameOccludesAtTheOriginAndDropsAbsentSets) {
  const Trial trial = two_subject_trial();
  const auto sets = subject_marker_sets(trial);
  Frame f;
  const std::vector<SetState> visible{SetState::Visible, SetState::Visible};
  subject_frame(trial, 1, sets, visible, AxisConversion::None, f);
  ASSERT_EQ(f.marker_sets.size(), 3U);
  EXPECT_EQ(f.marker_sets[1].name, "B");
  EXPECT_EQ(f.marker_sets[1].markers[1], (Vec3f{8, 8, 9}));  // offset 1 m along x
  EXPECT_EQ(f.marker_sets[2].name, "all");
  ASSERT_EQ(f.marker_sets[2].markers.size(), 4U);
  EXPECT_EQ(f.marker_sets[2].markers[3], (Vec3f{8, 8, 9}));
  ASSERT_EQ(f.labeled_markers.size(), 4U);
  EXPECT_EQ(f.labeled_markers[3].model_id(), 2U);
  EXPECT_EQ(f.labeled_markers[3].marker_id(), 2U);

  const std::vector<SetState> b_occluded{SetState::Visible, SetState::Occluded};
  subject_frame(trial, 1, sets, b_occluded, AxisConversion::None, f);
  ASSERT_EQ(f.marker_sets.size(), 3U);
  EXPECT_EQ(f.marker_sets[1].markers[0], (Vec3f{0, 0, 0}));
  EXPECT_EQ(f.marker_sets[1].markers[1], (Vec3f{0, 0, 0}));
  EXPECT_EQ(f.marker_sets[2].markers[3], (Vec3f{0, 0, 0}));
  ASSERT_EQ(f.labeled_markers.size(), 2U);
  EXPECT_EQ(f.labeled_markers[1].model_id(), 1U);

  const std::vector<SetState> a_absent{SetState::Absent, SetState::Visible};
  subject_frame(trial, 0, sets, a_absent, AxisConversion::None, f);
  ASSERT_EQ(f.marker_sets.size(), 2U);
  EXPECT_EQ(f.marker_sets[0].name, "B");
  EXPECT_EQ(f.marker_sets[0].markers[0], (Vec3f{2, 2, 3}));
  EXPECT_TRUE(std::isnan(f.marker_sets[0].markers[1].x)) << "a marker the file lacks stays NaN";
  ASSERT_EQ(f.labeled_markers.size(), 1U);
  EXPECT_EQ(f.labeled_markers[0].model_id(), 2U) << "model ids stay the set's own";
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
