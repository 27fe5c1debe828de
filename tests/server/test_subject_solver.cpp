// Several people in one stream (issue 16): each subject solved on its own by its own solver, its
// chains tagged with its name; a subject's absence does not touch the others; unmatched subjects
// reported; a subject added later keeps the others' state; no allocation per frame.
#include "server/subject_solver.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "protocol/trial.hpp"
#include "server/leg_solver_setup.hpp"
#include "server/pipeline.hpp"
#include "server/result_json.hpp"
#include "server/subscription.hpp"
#include "solver/synthetic_trial.hpp"
#include "tests/support/alloc_guard.hpp"
#include "tests/support/test_data.hpp"

namespace legik::server {
namespace {

Trial walk(double seconds = 4.0) {
  SynthOptions o;
  o.seconds = seconds;
  o.rate = 100.0;
  return make_synthetic_trial(o);
}

std::vector<ChainFrame> frames_for(const FrameSolver& s) {
  std::vector<ChainFrame> out(s.chains().size());
  for (std::size_t c = 0; c < out.size(); ++c) out[c].joint_count = s.chains()[c].joints.size();
  return out;
}

ChainConfig exact_config() {
  ChainConfig c;
  c.solver.deadline_us = 0.0;  // no wall-clock cut-off: results are reproducible
  return c;
}

//! The error of each joint's estimate against its marker, NaN where there is none.
double joint_error(const ChainFrame& c, std::size_t j) {
  if (c.status == SolveStatus::InvalidInput || !c.measured[j].allFinite()) return std::nan("");
  const Vec3& e = c.estimate[j].allFinite() ? c.estimate[j] : c.pos[j];
  return (e - c.measured[j]).norm();
}

//! Solves `combined` with a SubjectSolver and each part alone with its own solver; every joint's
//! error of every frame agrees to 0.1 mm (B's frames shifted by `shift`).
void expect_each_subject_as_alone(const Trial& a, const Trial& b, std::size_t shift) {
  const SubjectPart parts[] = {{&a, "A", {0.0, 0.0, 0.0}, 0}, {&b, "B", {3.0, 1.0, 0.0}, shift}};
  const Trial combined = combine_subjects(parts);
  SubjectSolver both(combined, leg_solver_factory(exact_config(), nullptr));
  ASSERT_EQ(both.subjects().size(), 2U);
  EXPECT_EQ(both.subjects()[0].name, "A");
  EXPECT_EQ(both.subjects()[1].name, "B");
  std::string note;
  auto alone_a = leg_solver_factory(exact_config(), nullptr)(a, "", note);
  auto alone_b = leg_solver_factory(exact_config(), nullptr)(b, "", note);
  ASSERT_EQ(both.chains().size(), alone_a->chains().size() + alone_b->chains().size());
  for (std::size_t c = 0; c < both.chains().size(); ++c) {
    EXPECT_EQ(both.chains()[c].subject, c < alone_a->chains().size() ? "A" : "B");
  }
  auto out = frames_for(both);
  auto out_a = frames_for(*alone_a);
  auto out_b = frames_for(*alone_b);
  std::size_t compared = 0;
  double worst = 0.0;
  for (std::size_t f = 0; f < combined.frame_count; ++f) {
    both.solve(combined.frame(f), out);
    if (f < a.frame_count) {
      alone_a->solve(a.frame(f), out_a);
      for (std::size_t c = 0; c < out_a.size(); ++c) {
        EXPECT_EQ(out[c].status, out_a[c].status) << "A frame " << f << " chain " << c;
        for (std::size_t j = 0; j < out_a[c].joint_count; ++j) {
          const double e1 = joint_error(out[c], j);
          const double e2 = joint_error(out_a[c], j);
          if (std::isnan(e2)) continue;
          ASSERT_FALSE(std::isnan(e1)) << "A frame " << f;
          worst = std::max(worst, std::abs(e1 - e2));
          ++compared;
        }
      }
    }
    if (f >= shift && f - shift < b.frame_count) {
      alone_b->solve(b.frame(f - shift), out_b);
      const std::size_t first = out_a.size();
      for (std::size_t c = 0; c < out_b.size(); ++c) {
        EXPECT_EQ(out[first + c].status, out_b[c].status) << "B frame " << f - shift << " chain " << c;
        for (std::size_t j = 0; j < out_b[c].joint_count; ++j) {
          const double e1 = joint_error(out[first + c], j);
          const double e2 = joint_error(out_b[c], j);
          if (std::isnan(e2)) continue;
          ASSERT_FALSE(std::isnan(e1)) << "B frame " << f - shift;
          worst = std::max(worst, std::abs(e1 - e2));
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(compared, 1000U);
  EXPECT_LT(worst, 1e-4) << "worst per-joint error difference, m";
}

TEST(SubjectSolver, AnUnprefixedStreamIsOneUnnamedSubjectSolvedAsBefore) {
  const Trial t = walk(2.0);
  SubjectSolver s(t, leg_solver_factory(exact_config(), nullptr));
  std::string note;
  auto alone = leg_solver_factory(exact_config(), nullptr)(t, "", note);
  ASSERT_EQ(s.subjects().size(), 1U);
  EXPECT_EQ(s.subjects()[0].name, "");
  ASSERT_EQ(s.chains().size(), alone->chains().size());
  for (const ChainInfo& c : s.chains()) EXPECT_EQ(c.subject, "");
  auto out = frames_for(s);
  auto ref = frames_for(*alone);
  for (std::size_t f = 0; f < t.frame_count; ++f) {
    s.solve(t.frame(f), out);
    alone->solve(t.frame(f), ref);
    for (std::size_t c = 0; c < out.size(); ++c) {
      for (std::size_t j = 0; j < out[c].joint_count; ++j) {
        ASSERT_EQ(out[c].pos[j].x(), ref[c].pos[j].x()) << f;  // the very same solve, bit for bit
      }
    }
  }
  EXPECT_EQ(s.subjects()[0].state, SubjectState::Tracking);
}

//! A second, shorter walker (1.6 m, seed 7) for the two-subject streams.
Trial second_walker(double noise_mm) {
  SynthOptions o;
  o.seconds = 3.0;
  o.rate = 100.0;
  o.seed = 7;
  o.noise_mm = noise_mm;
  o.height_m = 1.6;
  return make_synthetic_trial(o);
}

TEST(SubjectSolver, TwoSyntheticSubjectsEachSolveAsTheirOwnTrial) {
  const Trial a = walk(3.0);
  const Trial b = second_walker(2.0);
  expect_each_subject_as_alone(a, b, 40);
}

// Pipeline::warm's dry run before each frame: every subject's solve stays exactly what it was,
// and the subjects' states (tracking, absent) are untouched.
TEST(SubjectSolver, WarmBeforeEachFrameChangesNoSubjectsSolveOrState) {
  const Trial a = walk(3.0);
  const Trial b = second_walker(SynthOptions{}.noise_mm);
  const SubjectPart parts[] = {{&a, "A", {0.0, 0.0, 0.0}, 0}, {&b, "B", {3.0, 1.0, 0.0}, 40}};
  const Trial combined = combine_subjects(parts);
  SubjectSolver plain(combined, leg_solver_factory(exact_config(), nullptr), /*absent_after=*/5);
  SubjectSolver warmed(combined, leg_solver_factory(exact_config(), nullptr), /*absent_after=*/5);
  auto expected = frames_for(plain);
  auto out = frames_for(warmed);
  auto scratch = frames_for(warmed);
  std::size_t compared = 0;
  for (std::size_t f = 0; f + 1 < combined.frame_count; ++f) {
    plain.solve(combined.frame(f), expected);
    warmed.warm(combined.frame(f + 1), scratch);
    warmed.solve(combined.frame(f), out);
    for (std::size_t c = 0; c < out.size(); ++c) {
      ASSERT_EQ(out[c].status, expected[c].status) << "frame " << f << " chain " << c;
      for (std::size_t j = 0; j < out[c].joint_count; ++j) {
        if (expected[c].status == SolveStatus::InvalidInput) continue;
        ASSERT_EQ(out[c].pos[j], expected[c].pos[j]) << "frame " << f << " chain " << c;
        ++compared;
      }
    }
    for (std::size_t s = 0; s < plain.subjects().size(); ++s) {
      ASSERT_EQ(warmed.subjects()[s].state, plain.subjects()[s].state) << "frame " << f;
    }
  }
  EXPECT_GT(compared, 1000U);
}

TEST(SubjectSolver, TwoRealTrialsEachSolveAsTheirOwnTrial) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial a = load_trial((data / "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d").string());
  const Trial b = load_trial((data / "c3d/btk/PiG/PiG_Motion3_FF.c3d").string());
  expect_each_subject_as_alone(a, b, 50);
}

TEST(SubjectSolver, ASubjectThatLeavesIsAbsentAndTheOthersFramesStayOk) {
  const Trial a = walk(3.0);
  const SubjectPart parts[] = {{&a, "A", {0.0, 0.0, 0.0}, 0}, {&a, "B", {3.0, 0.0, 0.0}, 0}};
  const Trial t = combine_subjects(parts);
  SubjectSolver s(t, leg_solver_factory(exact_config(), nullptr), /*absent_after=*/10);
  auto out = frames_for(s);
  std::vector<Marker> frame(t.labels.size());
  const auto b_points = find_subjects(t)[1].points;
  for (std::size_t f = 0; f < 50; ++f) s.solve(t.frame(f), out);
  EXPECT_EQ(s.subjects()[1].state, SubjectState::Tracking);
  (void)s.take_state_change();
  for (std::size_t f = 50; f < 150; ++f) {
    const auto m = t.frame(f);
    std::copy(m.begin(), m.end(), frame.begin());
    for (const std::size_t p : b_points) frame[p] = Marker::missing();
    s.solve(frame, out);
    if (f < 59) {
      EXPECT_EQ(s.subjects()[1].state, SubjectState::Tracking) << "a short dropout is not absence";
    }
    EXPECT_EQ(frame_status(out, s.chains(), false), FrameStatus::Ok) << f;
    EXPECT_EQ(s.subjects()[0].state, SubjectState::Tracking);
  }
  EXPECT_EQ(s.subjects()[1].state, SubjectState::Absent);
  EXPECT_TRUE(s.take_state_change());
  EXPECT_FALSE(s.take_state_change());
  s.solve(t.frame(150), out);
  EXPECT_EQ(s.subjects()[1].state, SubjectState::Tracking) << "it resumes with its calibration";
  EXPECT_NE(out[s.subjects()[1].chains[0]].status, SolveStatus::InvalidInput);
  EXPECT_TRUE(s.take_state_change());
  // One leg of a present subject missing still makes the frame partial.
  const auto m = t.frame(151);
  std::copy(m.begin(), m.end(), frame.begin());
  for (std::size_t p : b_points) {
    const std::string& l = t.labels[p];
    if (l.rfind("B:L", 0) == 0 && l.find("ASI") == std::string::npos && l.find("PSI") == std::string::npos) {
      frame[p] = Marker::missing();  // B's left leg and foot, not its pelvis
    }
  }
  s.solve(frame, out);
  EXPECT_EQ(frame_status(out, s.chains(), false), FrameStatus::Partial);
}

TEST(SubjectSolver, ASubjectWhoseMarkersNothingMatchesIsReportedNotFatal) {
  const Trial a = walk(1.0);
  Trial props = a;
  for (std::size_t i = 0; i < props.labels.size(); ++i) props.labels[i] = "Prop" + std::to_string(i);
  const SubjectPart parts[] = {{&a, "A", {0.0, 0.0, 0.0}, 0}, {&props, "Wand", {1.0, 0.0, 0.0}, 0}};
  const Trial t = combine_subjects(parts);
  SubjectSolver s(t, leg_solver_factory(exact_config(), nullptr));
  ASSERT_EQ(s.subjects().size(), 2U);
  EXPECT_EQ(s.subjects()[1].name, "Wand");
  EXPECT_TRUE(s.subjects()[1].chains.empty());
  EXPECT_EQ(s.subjects()[1].unmatched, props.labels.size());
  EXPECT_NE(s.notes()[1].find("unmatched"), std::string::npos) << s.notes()[1];
  EXPECT_EQ(s.chains().size(), 2U);
  auto out = frames_for(s);
  s.solve(t.frame(10), out);
  EXPECT_NE(out[0].status, SolveStatus::InvalidInput);
  // Nothing solvable at all is an error naming the file.
  const SubjectPart only[] = {{&props, "Wand", {0.0, 0.0, 0.0}, 0}, {&props, "Rig", {1.0, 0.0, 0.0}, 0}};
  Trial none = combine_subjects(only);
  none.source = "props.c3d";
  try {
    SubjectSolver bad(none, leg_solver_factory(exact_config(), nullptr));
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("props.c3d"), std::string::npos) << e.what();
  }
}

TEST(SubjectSolver, LiveSubjectsCalibrateOnTheirOwnAndASubjectAddedLaterKeepsTheOthersState) {
  const Trial a = walk(4.0);
  const SubjectPart one[] = {{&a, "A", {0.0, 0.0, 0.0}, 0}};
  const Trial first = combine_subjects(one);
  LiveCalibration live;
  live.seconds = 0.5;
  live.rate_hz = 100.0;
  Trial labels;
  labels.labels = first.labels;
  labels.rate = 100.0;
  labels.source = "natnet test";
  SubjectSolver s(labels, leg_solver_factory(exact_config(), &live));
  auto out = frames_for(s);
  std::size_t f = 0;
  for (; f < 100; ++f) s.solve(first.frame(f), out);
  ASSERT_EQ(s.subjects()[0].state, SubjectState::Tracking);

  // Player B walks in: its asset's labels are appended, A keeps its calibration.
  const SubjectPart two[] = {{&a, "A", {0.0, 0.0, 0.0}, 0}, {&a, "B", {2.0, 0.0, 0.0}, 0}};
  const Trial both = combine_subjects(two);
  Trial grown = labels;
  grown.labels.clear();
  for (const Subject& sub : find_subjects(both)) {
    for (const std::size_t p : sub.points) grown.labels.push_back(both.labels[p]);
  }
  ASSERT_EQ(s.add_subjects(grown), 1U);
  EXPECT_EQ(s.add_subjects(grown), 0U) << "a subject is added once";
  ASSERT_EQ(s.subjects().size(), 2U);
  EXPECT_EQ(s.subjects()[1].name, "B");
  EXPECT_EQ(s.chains().size(), 4U);
  EXPECT_EQ(s.chains()[2].subject, "B");
  out = frames_for(s);
  // The grown stream's frames: A's labels first (unchanged indices), then B's.
  std::vector<Marker> frame(grown.labels.size());
  const auto subjects = find_subjects(both);
  const auto fill = [&](std::size_t k) {
    std::size_t i = 0;
    for (const Subject& sub : subjects) {
      for (const std::size_t p : sub.points) frame[i++] = both.frame(k)[p];
    }
  };
  fill(f);
  s.solve(frame, out);
  EXPECT_EQ(s.subjects()[0].state, SubjectState::Tracking) << "A goes on while B calibrates";
  EXPECT_NE(out[0].status, SolveStatus::InvalidInput);
  EXPECT_EQ(s.subjects()[1].state, SubjectState::Calibrating);
  EXPECT_TRUE(out[2].calibrating);
  EXPECT_EQ(frame_status(out, s.chains(), false), FrameStatus::Ok) << "a calibrating subject is absent from the status";
  for (++f; f < 200; ++f) {
    fill(f);
    s.solve(frame, out);
  }
  EXPECT_EQ(s.subjects()[1].state, SubjectState::Tracking);
  EXPECT_NE(out[2].status, SolveStatus::InvalidInput);
}

TEST(SubjectSolver, SubjectsTheConfigListsTakeItsNameAndTheirOwnModel) {
  const Trial a = walk(1.0);
  const SubjectPart parts[] = {{&a, "p1", {0.0, 0.0, 0.0}, 0}, {&a, "p2", {3.0, 0.0, 0.0}, 0}};
  const Trial t = combine_subjects(parts);
  ChainConfig patient = exact_config();
  patient.model = "thesis";
  std::map<std::string, ChainConfig> own{{"Patient", patient}};
  SubjectSolver s(t, leg_solver_factory(exact_config(), nullptr, nullptr, own), 30, SubjectNames{{"p1:", "Patient"}});
  ASSERT_EQ(s.subjects().size(), 2U);
  EXPECT_EQ(s.subjects()[0].name, "Patient");
  EXPECT_EQ(s.subjects()[1].name, "p2");
  EXPECT_EQ(s.chains()[0].subject, "Patient");
  EXPECT_EQ(s.chains()[0].model, "thesis");
  EXPECT_EQ(s.chains()[2].model, "tracked") << "a subject the config does not list: --model auto";
}

TEST(SubjectSolver, SegmentClusterLabelsGetTheClusterModelUnderAuto) {
  SynthOptions o;
  o.marker_set = MarkerSet::CastClusters;
  o.seconds = 4.0;
  const Trial t = make_synthetic_trial(o);
  SubjectSolver s(t, leg_solver_factory(exact_config(), nullptr));
  ASSERT_EQ(s.chains().size(), 2U);
  EXPECT_EQ(s.chains()[0].model, "cluster");
  EXPECT_EQ(s.chains()[0].markerset, "cast");
  EXPECT_EQ(s.chains()[0].roles, (std::vector<std::string>{"hip", "knee", "ankle", "toe"}));
  StreamInfo info;
  info.chains = s.chains();
  const nlohmann::json hello = nlohmann::json::parse(hello_message(info, "legikd test"));
  EXPECT_EQ(hello["chains"][0]["model"], "cluster") << hello.dump();
  auto out = frames_for(s);
  for (std::size_t f = 0; f < 300; ++f) s.solve(t.frame(f), out);
  EXPECT_NE(out[0].status, SolveStatus::InvalidInput);
  EXPECT_NE(out[1].status, SolveStatus::InvalidInput);
}

TEST(SubjectSolver, SolvingSeveralSubjectsDoesNotAllocate) {
  const Trial a = walk(2.0);
  std::vector<SubjectPart> parts;
  const char* names[] = {"P1", "P2", "P3", "P4"};
  for (std::size_t i = 0; i < 4; ++i) parts.push_back({&a, names[i], {static_cast<double>(i) * 2.0, 0.0, 0.0}, 0});
  const Trial t = combine_subjects(parts);
  SubjectSolver s(t, leg_solver_factory(exact_config(), nullptr));
  ASSERT_EQ(s.chains().size(), 8U);
  auto out = frames_for(s);
  for (std::size_t f = 0; f < 20; ++f) s.solve(t.frame(f), out);  // warm
  std::size_t count = 0;
  {
    test::AllocGuard guard;
    for (std::size_t f = 20; f < t.frame_count; ++f) s.solve(t.frame(f), out);
    count = guard.count();
  }
  EXPECT_EQ(count, 0U);
}

TEST(SubjectStream, HelloFramesAndSubscribeNameTheSubjects) {
  const Trial a = walk(1.0);
  const SubjectPart parts[] = {{&a, "A", {0.0, 0.0, 0.0}, 0}, {&a, "B", {3.0, 0.0, 0.0}, 0}};
  const Trial t = combine_subjects(parts);
  SubjectSolver s(t, leg_solver_factory(exact_config(), nullptr));
  StreamInfo info;
  info.source = {"replay", "two.c3d", 100.0};
  info.chains = s.chains();
  info.subjects = s.subjects();
  const auto hello = nlohmann::json::parse(hello_message(info, "legikd test"));
  ASSERT_EQ(hello["subjects"].size(), 2U);
  EXPECT_EQ(hello["subjects"][1]["name"], "B");
  EXPECT_EQ(hello["subjects"][1]["chains"], nlohmann::json::array({"left", "right"}));
  EXPECT_EQ(hello["chains"][2]["subject"], "B");
  EXPECT_EQ(hello["chains"][2]["name"], "left");
  const auto subjects = nlohmann::json::parse(subjects_message(info));
  EXPECT_EQ(subjects["op"], "subjects");
  EXPECT_EQ(subjects["chains"].size(), 4U);

  std::string error;
  const auto only_b = parse_subscribe(R"({"op":"subscribe","subjects":["B"]})", info, error);
  ASSERT_TRUE(only_b) << error;
  EXPECT_FALSE(only_b->wants_chain(0));
  EXPECT_TRUE(only_b->wants_chain(2));
  EXPECT_TRUE(only_b->wants_chain(3));
  const auto b_left = parse_subscribe(R"({"op":"subscribe","chains":["B:left"]})", info, error);
  ASSERT_TRUE(b_left) << error;
  EXPECT_TRUE(b_left->wants_chain(2));
  EXPECT_FALSE(b_left->wants_chain(0));
  const auto lefts = parse_subscribe(R"({"op":"subscribe","chains":["left"],"subjects":["A"]})", info, error);
  ASSERT_TRUE(lefts) << error;
  EXPECT_TRUE(lefts->wants_chain(0));
  EXPECT_FALSE(lefts->wants_chain(1));
  EXPECT_FALSE(lefts->wants_chain(2));
  EXPECT_FALSE(parse_subscribe(R"({"op":"subscribe","subjects":["C"]})", info, error));
  EXPECT_NE(error.find("unknown subject 'C'"), std::string::npos) << error;

  FrameRecord frame;
  frame.chains = frames_for(s);
  s.solve(t.frame(5), frame.chains);
  FrameWriter writer;
  const auto j = nlohmann::json::parse(writer.write(frame, info, *only_b));
  ASSERT_EQ(j["chains"].size(), 2U);
  EXPECT_EQ(j["chains"][0]["subject"], "B");
}

}  // namespace
}  // namespace legik::server
