// The leg tracker's per-frame solve allocates nothing: counted operator new, and (this executable
// compiles the solver sources with EIGEN_RUNTIME_NO_MALLOC) any Eigen heap allocation aborts.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solver/leg_model.hpp"
#include "solver/synthetic_trial.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik {
namespace {

TEST(LegNoAlloc, EveryModelVariantAndAlgorithmSolvesWithoutAllocating) {
  SynthOptions o;
  o.seconds = 4.0;
  o.noise_mm = 1.0;
  const Trial trial = make_synthetic_trial(o);
  std::vector<LegModelConfig> configs;
  for (std::string_view alg : solver_names()) {
    for (std::string_view v : thesis_variant_names()) {
      LegModelConfig c;
      c.variant = parse_thesis_variant(v);
      c.algorithm = std::string(alg);
      configs.push_back(c);
      c.marker_set = "plug-in-gait-no-heel";  // the heel-less chain: a regressed hip centre per frame
      configs.push_back(c);
    }
    LegModelConfig t;
    t.model = LegModelKind::Tracked;
    t.algorithm = std::string(alg);
    configs.push_back(t);
  }
  Trial gappy = trial;  // missing markers take the invalid-input path: no allocation either
  for (std::size_t f = 250; f < 260; ++f) gappy.frame(f)[*gappy.find("LTOE")] = Marker::missing();
  for (const LegModelConfig& config : configs) {
    LegTracker tracker(config, trial.labels);
    (void)tracker.calibrate(trial);
    FrameResult out;
    tracker.solve(trial.frame(0), out);  // first call outside the guard
    std::size_t count = 0;
    {
      const test::AllocGuard guard;
      for (std::size_t f = 200; f < 300; ++f) tracker.solve(gappy.frame(f), out);
      count = guard.count();
    }
    EXPECT_EQ(count, 0u) << to_string(config.model) << " " << to_string(config.variant) << " "
                         << config.algorithm << " " << config.marker_set;
  }
}

TEST(LegNoAlloc, TheClusterModelSolvesWithoutAllocating) {
  SynthOptions o;
  o.marker_set = MarkerSet::CastClusters;
  o.seconds = 4.0;
  o.noise_mm = 1.0;
  const Trial trial = make_synthetic_trial(o);
  Trial gappy = trial;  // one thigh marker lost (3 remain: solved), then the whole shank (not solved)
  for (std::size_t f = 230; f < 250; ++f) gappy.frame(f)[*gappy.find("L_THIGH_2")] = Marker::missing();
  for (std::size_t f = 250; f < 260; ++f) {
    for (const char* l : {"R_SHANK_1", "R_SHANK_2", "R_SHANK_3", "R_SHANK_4"}) gappy.frame(f)[*gappy.find(l)] = Marker::missing();
  }
  for (std::string_view alg : solver_names()) {
    LegModelConfig c;
    c.model = LegModelKind::Cluster;
    c.algorithm = std::string(alg);
    LegTracker tracker(c, trial.labels);
    (void)tracker.calibrate(trial);
    FrameResult out;
    tracker.solve(trial.frame(0), out);  // first call outside the guard
    std::size_t count = 0;
    std::size_t invalid = 0;
    {
      const test::AllocGuard guard;
      for (std::size_t f = 200; f < 300; ++f) {
        tracker.solve(gappy.frame(f), out);
        invalid += out.legs[1].status == SolveStatus::InvalidInput ? 1 : 0;
      }
      count = guard.count();
    }
    EXPECT_EQ(count, 0u) << "cluster " << c.algorithm;
    EXPECT_EQ(invalid, 10u) << "cluster " << c.algorithm;  // the frames without the right shank
  }
}

}  // namespace
}  // namespace legik
