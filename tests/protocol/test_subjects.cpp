// Subjects of a recording: label prefixes, SUBJECTS:NAMES, one subject's trial, combining trials.
#include "protocol/subjects.hpp"

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "tests/protocol/c3d_test_util.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

Trial labelled(std::vector<std::string> labels, std::size_t frames = 3) {
  Trial t = test::synthetic_trial(labels.size(), frames);
  t.labels = std::move(labels);
  return t;
}

TEST(Subjects, AFileWithoutPrefixesIsOneUnnamedSubject) {
  const Trial t = labelled({"LASI", "RASI", "LKNE"});
  const auto subjects = find_subjects(t);
  ASSERT_EQ(subjects.size(), 1U);
  EXPECT_EQ(subjects[0].name, "");
  EXPECT_EQ(subjects[0].prefix, "");
  EXPECT_EQ(subjects[0].points, (std::vector<std::size_t>{0, 1, 2}));
  const Trial one = subject_trial(t, subjects[0]);
  EXPECT_EQ(one.labels, t.labels);
  EXPECT_EQ(one.frame_count, t.frame_count);
  for (std::size_t i = 0; i < t.markers.size(); ++i) {
    EXPECT_EQ(one.markers[i].valid(), t.markers[i].valid());
    if (t.markers[i].valid()) {
      EXPECT_EQ(one.markers[i].x, t.markers[i].x);
    }
  }
}

TEST(Subjects, PrefixesGroupLabelsInFileOrderAndUnprefixedOnesAreTheirOwnSubject) {
  const Trial t = labelled({"A:LASI", "B:LASI", "*12", "A:LKNE", "B:LKNE", "Lab:Rig:X"});
  const auto subjects = find_subjects(t);
  ASSERT_EQ(subjects.size(), 4U);
  EXPECT_EQ(subjects[0].name, "A");
  EXPECT_EQ(subjects[0].points, (std::vector<std::size_t>{0, 3}));
  EXPECT_EQ(subjects[1].name, "B");
  EXPECT_EQ(subjects[1].points, (std::vector<std::size_t>{1, 4}));
  EXPECT_EQ(subjects[2].name, "");  // unlabelled markers: reported by callers, not dropped
  EXPECT_EQ(subjects[2].points, (std::vector<std::size_t>{2}));
  EXPECT_EQ(subjects[3].prefix, "Lab:Rig:");  // everything up to the last ':'
  EXPECT_EQ(subjects[3].name, "Lab:Rig");
  const Trial b = subject_trial(t, subjects[1]);
  EXPECT_EQ(b.labels, (std::vector<std::string>{"LASI", "LKNE"}));
  EXPECT_EQ(b.frame(2)[1].x, t.frame(2)[4].x);
}

TEST(Subjects, DeclaredNamesWinOverPrefixes) {
  Trial t = labelled({"p1:LASI", "p2:LASI"});
  t.declared_subjects = {{"Patient", "p1:"}, {"Therapist", "p2:"}};
  const auto subjects = find_subjects(t);
  ASSERT_EQ(subjects.size(), 2U);
  EXPECT_EQ(subjects[0].name, "Patient");
  EXPECT_EQ(subjects[1].name, "Therapist");
  Trial plain = labelled({"LASI"});
  plain.declared_subjects = {{"Solo", ""}};  // USES_PREFIXES 0
  EXPECT_EQ(find_subjects(plain).at(0).name, "Solo");
}

TEST(Subjects, CombinedTrialsKeepEachSubjectsMarkersOffsetAndShifted) {
  const Trial a = labelled({"LASI", "LKNE"}, 4);
  const Trial b = labelled({"LASI", "LKNE", "LTOE"}, 3);
  const SubjectPart parts[] = {{&a, "A", {0, 0, 0}, 0}, {&b, "B", {2.0, -1.0, 0.5}, 2}};
  const Trial c = combine_subjects(parts);
  EXPECT_EQ(c.frame_count, 5U);
  EXPECT_EQ(c.labels, (std::vector<std::string>{"A:LASI", "A:LKNE", "B:LASI", "B:LKNE", "B:LTOE"}));
  EXPECT_EQ(c.declared_subjects, (std::vector<DeclaredSubject>{{"A", "A:"}, {"B", "B:"}}));
  const auto subjects = find_subjects(c);
  ASSERT_EQ(subjects.size(), 2U);
  const Trial back_a = subject_trial(c, subjects[0]);
  const Trial back_b = subject_trial(c, subjects[1]);
  for (std::size_t k = 0; k < a.frame_count; ++k) {
    for (std::size_t j = 0; j < a.labels.size(); ++j) {
      const Marker m = a.frame(k)[j];
      ASSERT_EQ(back_a.frame(k)[j].valid(), m.valid());
      if (m.valid()) {
        EXPECT_EQ(back_a.frame(k)[j].y, m.y);
      }
    }
  }
  EXPECT_FALSE(back_a.frame(4)[0].valid());  // past A's end
  EXPECT_FALSE(back_b.frame(1)[0].valid());  // before B's start
  for (std::size_t k = 0; k < b.frame_count; ++k) {
    for (std::size_t j = 0; j < b.labels.size(); ++j) {
      const Marker m = b.frame(k)[j];
      ASSERT_EQ(back_b.frame(k + 2)[j].valid(), m.valid());
      if (m.valid()) {
        EXPECT_DOUBLE_EQ(back_b.frame(k + 2)[j].x, m.x + 2.0);
        EXPECT_DOUBLE_EQ(back_b.frame(k + 2)[j].y, m.y - 1.0);
        EXPECT_DOUBLE_EQ(back_b.frame(k + 2)[j].z, m.z + 0.5);
      }
    }
  }
}

TEST(Subjects, CombiningRefusesWhatCannotBeOneRecording) {
  const Trial a = labelled({"LASI"});
  Trial fast = labelled({"LASI"});
  fast.rate = 200.0;
  const auto refuses = [](std::vector<SubjectPart> parts, const std::string& what) {
    try {
      (void)combine_subjects(parts);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refuses({{&a, "A"}, {&fast, "B"}}, "200");
  refuses({{&a, "A"}, {&a, "A"}}, "twice");
  refuses({{&a, "A:B"}}, "without ':'");
  refuses({{&a, ""}}, "non-empty");
  refuses({}, "no parts");
}

TEST(Subjects, TheSubjectsGroupSurvivesAC3dRoundTrip) {
  const Trial a = labelled({"LASI", "LKNE"}, 4);
  const Trial b = labelled({"RASI"}, 4);
  const SubjectPart parts[] = {{&a, "Patient"}, {&b, "Therapist"}};
  const Trial c = combine_subjects(parts);
  const auto bytes = encode_c3d(c3d_from_trial(c));
  const Trial back = to_trial(parse_c3d(bytes, "combined.c3d"));
  EXPECT_EQ(back.labels, c.labels);
  EXPECT_EQ(back.declared_subjects, c.declared_subjects);
  ASSERT_EQ(find_subjects(back).size(), 2U);
  EXPECT_EQ(find_subjects(back)[1].name, "Therapist");
}

// Real files: Vicon prefixes ("IS070607:LASI", "Matt:LKNE") beside unprefixed extra markers.
TEST(Subjects, RealFilesWithSubjectPrefixes) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial one = to_trial(read_c3d(data / "c3d/c3dorg/sample25/analogfpscale04.c3d", {.analog = false}));
  const auto s1 = find_subjects(one);
  ASSERT_EQ(s1.size(), 2U);
  EXPECT_EQ(s1[0].name, "IS070607");
  EXPECT_EQ(s1[0].points.size(), 16U);
  EXPECT_EQ(s1[1].name, "");  // Vicon's unlabelled trajectory "*16", not part of the subject
  EXPECT_EQ(one.labels[s1[1].points.at(0)], "*16");
  EXPECT_TRUE(subject_trial(one, s1[0]).find("LKNE").has_value());

  const Trial two = to_trial(read_c3d(data / "c3d/c3dorg/sample04/sub_labels.c3d", {.analog = false}));
  const auto s2 = find_subjects(two);
  ASSERT_GE(s2.size(), 2U);
  EXPECT_EQ(s2[0].name, "Matt");
  const auto unnamed = std::find_if(s2.begin(), s2.end(), [](const Subject& s) { return s.prefix.empty(); });
  ASSERT_NE(unnamed, s2.end());
  EXPECT_EQ(two.labels[unnamed->points.front()], "N");  // the unprefixed markers, kept apart

  const Trial plain = to_trial(read_c3d(data / "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d", {.analog = false}));
  // Nexus declares the subject but writes no prefixes (SUBJECTS:USES_PREFIXES 0).
  ASSERT_EQ(find_subjects(plain).size(), 1U);
  EXPECT_EQ(find_subjects(plain)[0].name, "BELT_C");
  EXPECT_EQ(find_subjects(plain)[0].prefix, "");
}

}  // namespace
}  // namespace legik
