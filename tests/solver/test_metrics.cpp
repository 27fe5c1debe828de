#include "solver/metrics.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "solver/synthetic_trial.hpp"
#include "solver/trial_runner.hpp"

namespace legik {
namespace {

TEST(Metrics, StatsOfKnownSamples) {
  std::vector<double> v{4.0, 1.0, 3.0, 2.0, 5.0};
  const ErrorStats s = compute_stats(v);
  EXPECT_EQ(s.count, 5u);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 5.0);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.var, 2.0);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(11.0));
  EXPECT_DOUBLE_EQ(s.p95, 4.8);
  std::vector<double> none;
  EXPECT_EQ(compute_stats(none).count, 0u);
}

LegLayout layout() {
  LegLayout l;
  l.joint_names = {"origin", "knee", "toe"};
  l.segment_lengths = {1.0, 1.0};
  l.point_names = {"knee"};
  l.point_markers = {"KNE"};
  return l;
}

FrameResult frame(double knee_err, double length_err, SolveStatus status) {
  FrameResult f;
  for (LegResult& leg : f.legs) {
    leg.joint_count = 3;
    leg.joints[0] = Vec3::Zero();
    leg.joints[1] = Vec3(0, 0, -1.0 - length_err);
    leg.joints[2] = leg.joints[1] + Vec3(1, 0, 0);
    leg.point_count = 1;
    leg.estimated[0] = leg.joints[1];
    leg.measured[0] = leg.joints[1] + Vec3(0, knee_err, 0);
    leg.status = status;
    leg.iterations = 2;
  }
  return f;
}

TEST(Metrics, OnlyFramesAfterTheWindowCount) {
  std::vector<FrameResult> frames{frame(0.5, 0.3, SolveStatus::Converged),
                                  frame(0.1, 0.0, SolveStatus::Converged),
                                  frame(0.3, 0.001, SolveStatus::Degraded),
                                  frame(9.0, 5.0, SolveStatus::InvalidInput)};
  const TrialMetrics m = compute_trial_metrics({layout(), layout()}, frames, 1);
  EXPECT_EQ(m.first_evaluated_frame, 1u);
  EXPECT_EQ(m.frames_evaluated, 3u);
  EXPECT_EQ(m.legs_invalid, 2u);
  EXPECT_EQ(m.legs_degraded, 2u);
  ASSERT_NE(m.point("left.knee"), nullptr);
  EXPECT_EQ(m.point("left.knee")->marker, "KNE");
  EXPECT_EQ(m.point("left.knee")->magnitude.count, 2u);
  EXPECT_NEAR(m.mean_error("knee"), 0.2, 1e-12);
  EXPECT_NEAR(m.max_error("knee"), 0.3, 1e-12);
  EXPECT_NEAR(m.point("right.knee")->abs_y.mean, 0.2, 1e-12);
  EXPECT_NEAR(m.point("right.knee")->abs_x.max, 0.0, 1e-12);
  EXPECT_NEAR(m.max_segment_deviation(), 0.001, 1e-9);
  EXPECT_EQ(m.segments.size(), 4u);
  EXPECT_EQ(m.segments[0].name, "left.origin-knee");
  EXPECT_DOUBLE_EQ(m.iterations.median, 2.0);
}

// The segment deviation is measured on the solver's output joints against the calibrated
// lengths of the layout: exact solvers give rounding noise, and a result whose joint moved along
// its segment shows exactly that change.
TEST(Metrics, SegmentDeviationComesFromTheSolvedJoints) {
  SynthOptions o;
  o.seconds = 2.0;
  const Trial trial = make_synthetic_trial(o);
  TrialRun run = run_trial(trial, LegModelConfig{});
  const std::size_t first = run.metrics.first_evaluated_frame;
  ASSERT_LT(first + 10, run.frames.size());
  EXPECT_LT(run.metrics.max_segment_deviation(), 1e-9);
  EXPECT_EQ(compute_trial_metrics(run.layouts, run.frames, first).max_segment_deviation(),
            run.metrics.max_segment_deviation());
  // Perturb one evaluated frame: the left heel moves 0.37 mm away from the knee along the shank.
  LegResult& leg = run.frames[first + 5].legs[0];
  ASSERT_NE(leg.status, SolveStatus::InvalidInput);
  const Vec3 shank = (leg.joints[2] - leg.joints[1]).normalized();
  const double before = (leg.joints[2] - leg.joints[1]).norm() - run.layouts[0].segment_lengths[1];
  leg.joints[2] += 0.37e-3 * shank;
  leg.joints[3] += 0.37e-3 * shank;  // the toe moves with it: only the knee-heel segment changes
  const TrialMetrics m = compute_trial_metrics(run.layouts, run.frames, first);
  EXPECT_NEAR(m.max_segment_deviation(), 0.37e-3 + before, 1e-9);
  for (const SegmentMetrics& s : m.segments) {
    EXPECT_EQ(s.max_abs_deviation > 1e-6, s.name == "left.knee-heel") << s.name;
  }
  // A perturbation inside the calibration window is not scored.
  run.frames[first - 1].legs[1].joints[1] += Vec3(0.01, 0.0, 0.0);
  EXPECT_NEAR(compute_trial_metrics(run.layouts, run.frames, first).max_segment_deviation(),
              m.max_segment_deviation(), 1e-15);
}

// Repeats of one run keep each frame's fastest solve (frame and legs) and nothing else.
TEST(Metrics, KeepFastestTakesThePerFrameMinimumOfTheSolveTimes) {
  SynthOptions o;
  o.seconds = 1.0;
  const Trial trial = make_synthetic_trial(o);
  TrialRun a = run_trial(trial, LegModelConfig{});
  TrialRun b = a;
  ASSERT_GE(a.frames.size(), 3u);
  a.frames[0].solve_us = 9.0;
  b.frames[0].solve_us = 4.0;
  a.frames[1].solve_us = 3.0;
  b.frames[1].solve_us = 7.0;
  a.frames[2].legs[1].solve_us = 5.0;
  b.frames[2].legs[1].solve_us = 2.5;
  const Vec3 knee = a.frames[2].legs[1].joints[1];
  b.frames[2].legs[1].joints[1] += Vec3(1.0, 0.0, 0.0);  // results are not taken from the repeat
  keep_fastest(a.frames, b.frames);
  EXPECT_EQ(a.frames[0].solve_us, 4.0);
  EXPECT_EQ(a.frames[1].solve_us, 3.0);
  EXPECT_EQ(a.frames[2].legs[1].solve_us, 2.5);
  EXPECT_EQ(a.frames[2].legs[1].joints[1], knee);
  b.frames.pop_back();
  EXPECT_THROW(keep_fastest(a.frames, b.frames), std::invalid_argument);
}

}  // namespace
}  // namespace legik
