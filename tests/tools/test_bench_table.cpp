// The leaderboard's columns from known metrics: the segment-deviation column shows what the
// metric measured (in µm), including a deliberately broken length.
#include "tools/bench_table.hpp"

#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace legik::cli {
namespace {

//! One frame after a one-frame calibration window; each leg's single segment is 0.5 m long
//! plus `stretch` metres.
BenchResult result(double stretch) {
  LegLayout layout{{"hip", "knee"}, {0.5}, {"knee"}, {"KNE"}};
  std::vector<FrameResult> frames(2);
  for (FrameResult& f : frames) {
    for (LegResult& leg : f.legs) {
      leg.joint_count = 2;
      leg.joints[0] = Vec3(0.0, 0.0, 1.0);
      leg.joints[1] = Vec3(0.0, 0.0, 0.5 - stretch);
      leg.point_count = 1;
      leg.estimated[0] = leg.joints[1];
      leg.measured[0] = leg.joints[1] + Vec3(0.01, 0.0, 0.0);
      leg.status = SolveStatus::Converged;
    }
  }
  BenchResult r{"walk.c3d", "thesis", "unconstrained", "fabrik", {}, 1, 2, "", "", 1};
  r.metrics = compute_trial_metrics({layout, layout}, frames, 1);
  return r;
}

//! The "max segment dev (µm)" cell of the single row of `markdown`.
std::string deviation_cell(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string line;
  for (int i = 0; i < 3; ++i) std::getline(in, line);
  std::vector<std::string> cells;
  std::istringstream row(line);
  for (std::string cell; std::getline(row, cell, '|');) cells.push_back(cell);
  return cells.size() > 7 ? cells[7] : "";
}

TEST(BenchTable, SegmentDeviationColumnShowsMicrometres) {
  EXPECT_EQ(deviation_cell(bench_markdown({result(0.0)})), " 0 ");
  EXPECT_EQ(deviation_cell(bench_markdown({result(2e-15)})), " 2e-09 ");  // rounding noise
  EXPECT_EQ(deviation_cell(bench_markdown({result(37e-6)})), " 37.0 ");
  EXPECT_EQ(deviation_cell(bench_markdown({result(-1.2e-3)})), " 1200.0 ");
  EXPECT_NEAR(bench_json({result(37e-6)})["results"][0]["segment_dev_max_m"].get<double>(), 37e-6, 1e-12);
}

}  // namespace
}  // namespace legik
