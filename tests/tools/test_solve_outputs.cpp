#include "tools/solve_outputs.hpp"

#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tests/support/test_data.hpp"
#include "tools/commands.hpp"
#include "tools/output_set.hpp"

namespace legik::cli {
namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

//! Two legs of three joints (hip, knee, toe) and one compared point (knee); three frames, the
//! first is calibration; in frame 2 the right leg had no input.
SolvedTrial sample_run() {
  SolvedTrial run;
  run.source = "walk.c3d";
  run.rate = 100.0;
  run.frame_count = 3;
  run.markerset = "plugin-gait";
  run.model = "thesis";
  run.variant = "unconstrained";
  run.algorithm = "fabrik";
  for (std::size_t leg = 0; leg < 2; ++leg) {
    const std::string s = leg == 0 ? "L" : "R";
    run.layouts[leg] = {{s + "ASI", s + "KNE", s + "TOE"}, {0.5, 0.4}, {"knee"}, {s + "KNE"}};
  }
  run.frames.resize(3);
  for (std::size_t f = 0; f < 3; ++f) {
    for (std::size_t leg = 0; leg < 2; ++leg) {
      LegResult& r = run.frames[f].legs[leg];
      r.joint_count = 3;
      r.joints[0] = {0.0, 0.0, 1.0};
      r.joints[1] = {0.0, 0.0, 0.5};
      r.joints[2] = {0.0, 0.4, 0.5};
      r.point_count = 1;
      r.estimated[0] = r.joints[1];
      r.measured[0] = {0.03, 0.0, 0.46};  // delta = (-0.03, 0, 0.04): |delta| = 0.05
      r.status = SolveStatus::Converged;
      r.iterations = 3;
    }
  }
  run.frames[2].legs[1].status = SolveStatus::InvalidInput;
  run.first_evaluated_frame = 1;
  run.metrics.first_evaluated_frame = 1;
  run.metrics.frames_evaluated = 2;
  run.metrics.points = {{"left.knee", "LKNE", {2, 0.05, 0.05, 0.05, 0.05, 0, 0, 0.05, 0.05, 0.05}, {}, {}, {}}};
  run.metrics.segments = {{"left.LASI-LKNE", 0.5, 0.001}};
  return run;
}

TEST(SolveOutputs, DistancesHaveOneRowPerFrameAndOneColumnPerSegment) {
  const auto rows = lines(distances_csv(sample_run()));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0], "frame,time_s,evaluated,left.LASI-LKNE,left.LKNE-LTOE,right.RASI-RKNE,right.RKNE-RTOE");
  EXPECT_EQ(rows[1], "0,0.000000,0,0.500000,0.400000,0.500000,0.400000");
  EXPECT_EQ(rows[3], "2,0.020000,1,0.500000,0.400000,,");
}

TEST(SolveOutputs, DeltaHasOneRowPerFrameAndPoint) {
  const auto rows = lines(delta_csv(sample_run()));
  ASSERT_EQ(rows.size(), 1u + 3u * 2u);
  EXPECT_EQ(rows[0], "frame,time_s,evaluated,joint,marker,measured_x,measured_y,measured_z,solved_x,solved_y,"
                     "solved_z,delta_x,delta_y,delta_z,delta_m");
  EXPECT_EQ(rows[1], "0,0.000000,0,left.knee,LKNE,0.030000,0.000000,0.460000,0.000000,0.000000,0.500000,"
                     "-0.030000,0.000000,0.040000,0.050000");
  // Right leg unsolved in frame 2: measured kept, solved and delta empty.
  EXPECT_EQ(rows[6], "2,0.020000,1,right.knee,RKNE,0.030000,0.000000,0.460000,,,,,,,");
}

// The metre cells are written by a fast integer path: the text must be what "{:.6f}" gives,
// for seeded random coordinates over the lab's range, signs, negative zero and huge values.
TEST(SolveOutputs, MetreCellsMatchSixDecimalFormatting) {
  SolvedTrial run = sample_run();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-3.0, 3.0);
  std::vector<double> values{-0.0, 0.0, -1e-9, 4e-7, 5e-7, 0.0000015, -2.5e-6, 123456.789012345, 1e16, -3e17};
  while (values.size() < 3000) values.push_back(coord(rng) * (values.size() % 7 == 0 ? 1e-4 : 1.0));
  run.frames.assign(values.size() / 3, run.frames[0]);
  run.frame_count = run.frames.size();
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    run.frames[f].legs[0].measured[0] = {values[3 * f], values[3 * f + 1], values[3 * f + 2]};
  }
  const auto rows = lines(delta_csv(run));
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    const std::string& row = rows[1 + 2 * f];
    const std::string expected = fmt::format(",LKNE,{:.6f},{:.6f},{:.6f},", values[3 * f], values[3 * f + 1],
                                             values[3 * f + 2]);
    ASSERT_NE(row.find(expected), std::string::npos) << row << " vs " << expected;
  }
}

TEST(SolveOutputs, SummaryCsvAndJsonCarryTheMetrics) {
  const SolvedTrial run = sample_run();
  const auto rows = lines(summary_csv(run));
  EXPECT_EQ(rows[0], "kind,name,marker,quantity,unit,count,min,max,mean,median,std,var,rmse,p95,p99");
  EXPECT_EQ(rows[1], "point,left.knee,LKNE,magnitude,m,2,0.05,0.05,0.05,0.05,0,0,0.05,0.05,0.05");
  EXPECT_EQ(rows[5], "segment,left.LASI-LKNE,,calibrated_length,m,1,,0.5,,,,,,,");
  EXPECT_EQ(rows[6], "segment,left.LASI-LKNE,,abs_deviation,m,1,,0.001,,,,,,,");
  EXPECT_EQ(rows.back(), "frames,solved,,count,frames,1,,,,,,,,,");
  const auto j = summary_json(run);
  EXPECT_EQ(j["frames_total"], 3);
  EXPECT_EQ(j["frames_evaluated"], 2);
  EXPECT_EQ(j["frames_solved"], 1);
  EXPECT_DOUBLE_EQ(j["joints"]["left.knee"]["magnitude_m"]["p95"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(j["segment_dev_max_m"].get<double>(), 0.001);
  for (const char* key : {"iterations", "solve_us"}) {
    EXPECT_TRUE(j[key].contains("p50") && j[key].contains("p99")) << key;
  }
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(OutputSet, PublishesAllFilesTogether) {
  const auto dir = test::scratch_dir("output_set_ok");
  OutputSet set;
  set.add(dir / "a.csv", std::string("a\n"));
  set.add(dir / "b.csv", std::string("b\n"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.csv"));
  set.commit();
  EXPECT_EQ(read(dir / "a.csv"), "a\n");
  EXPECT_EQ(read(dir / "b.csv"), "b\n");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 2);
}

TEST(OutputSet, AFailureLeavesNoFileBehind) {
  const auto dir = test::scratch_dir("output_set_fail");
  OutputSet set;
  set.add(dir / "a.csv", std::string("a\n"));
  set.add(dir / "missing" / "b.csv", std::string("b\n"));
  try {
    set.commit();
    FAIL() << "no exception";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot write " + (dir / "missing" / "b.csv").string() +
                                         ": No such file or directory");
  }
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 0);
  EXPECT_THROW(OutputSet::probe(dir / "missing" / "c.csv"), UsageError);
  EXPECT_NO_THROW(OutputSet::probe(dir / "c.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "c.csv"));
}

}  // namespace
}  // namespace legik::cli
