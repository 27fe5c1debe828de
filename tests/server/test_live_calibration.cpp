// Live calibration in LegTrackerSolver: chains are "calibrating" until the window of fully
// visible frames is collected (into storage allocated at construction), then solved; and the
// legikd solver setup reads the chain schema through config/leg_setup (constraints, explicit
// chains, calibration trial).
#include "server/leg_tracker_solver.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "config/config_error.hpp"
#include "config/leg_setup.hpp"
#include "server/leg_solver_setup.hpp"
#include "server/result_json.hpp"
#include "solver/leg_model.hpp"
#include "solver/synthetic_trial.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik::server {
namespace {

Trial walk() {
  SynthOptions o;
  o.seconds = 4.0;
  o.rate = 100.0;
  return make_synthetic_trial(o);
}

Trial labels_only(const Trial& t) {
  Trial s;
  s.source = "natnet test";
  s.labels = t.labels;
  s.rate = t.rate;
  return s;
}

LegSetup setup_for(const ChainConfig& c, const Trial& t) {
  const std::array<ChainOrigin, 2> origins{ChainOrigin{"/l", "/lc"}, ChainOrigin{"/r", "/rc"}};
  auto s = make_leg_setup(c, t, nullptr, origins);
  EXPECT_TRUE(s.has_value());
  return *s;
}

LegModelConfig plugin_gait_model(const Trial& t) {
  ChainConfig config;
  config.markerset = "plugin-gait";
  config.model = "thesis";  // the chain model: its measured joints are markers (the default here is tracked)
  return setup_for(config, t).model;
}

LiveCalibration live_window(double seconds, double rate_hz) {
  LiveCalibration live;
  live.seconds = seconds;
  live.rate_hz = rate_hz;
  return live;
}

std::vector<ChainFrame> frames_for(const FrameSolver& s) {
  std::vector<ChainFrame> out(s.chains().size());
  for (std::size_t c = 0; c < out.size(); ++c) out[c].joint_count = s.chains()[c].joints.size();
  return out;
}

TEST(LiveCalibration, CalibratingUntilTheWindowOfVisibleFramesThenSolved) {
  const Trial trial = walk();
  LegTrackerSolver solver(plugin_gait_model(trial), trial.labels, live_window(0.5, 100.0));
  EXPECT_EQ(solver.calibration_frames_needed(), 50U);
  auto out = frames_for(solver);
  const std::size_t lkne = *trial.find("LKNE");
  std::vector<Marker> frame(trial.labels.size());
  std::size_t fed = 0;
  {
    test::AllocGuard guard;
    // Every other frame lacks a chain marker: it is published but not collected.
    for (; solver.calibration_frames() + 1 < 50; ++fed) {
      const auto m = trial.frame(fed);
      std::copy(m.begin(), m.end(), frame.begin());
      if (fed % 2 == 1) frame[lkne] = Marker::missing();
      solver.solve(frame, out);
      ASSERT_FALSE(solver.calibrated());
      ASSERT_TRUE(out[0].calibrating);
      ASSERT_EQ(out[0].status, SolveStatus::InvalidInput);
      // What the frame's "calibration" object (and the dashboard's progress bar) shows.
      ASSERT_EQ(out[0].calibration_frames, solver.calibration_frames());
      ASSERT_EQ(out[0].calibration_needed, 50U);
      ASSERT_TRUE(out[0].measured[0].allFinite());  // the measured markers are published
    }
    EXPECT_EQ(guard.count(), 0U) << "collecting must not allocate";
  }
  EXPECT_EQ(fed, 97U);  // 49 visible frames out of 97 fed
  solver.solve(trial.frame(fed++), out);  // the 50th visible frame completes the window
  EXPECT_TRUE(solver.calibrated());
  std::size_t converged = 0;
  for (std::size_t k = fed; k < trial.frame_count; ++k) {
    solver.solve(trial.frame(k), out);
    EXPECT_FALSE(out[0].calibrating);
    converged += out[0].status != SolveStatus::InvalidInput && out[1].status != SolveStatus::InvalidInput;
  }
  EXPECT_EQ(converged, trial.frame_count - fed);
}

TEST(LiveCalibration, TrackedModelPublishesItsKneeMarkerEstimateBesideTheKneeJoint) {
  // The same tracked model calibrated on the same trial offline (LegTracker, what legik solve
  // runs): the stream's knee-marker estimate is the offline estimate, its joint the chain's knee.
  const Trial trial = walk();
  ChainConfig config;
  config.markerset = "plugin-gait";
  config.model = "tracked";
  const LegModelConfig model = setup_for(config, trial).model;
  CalibrationWindow window;
  LegTrackerSolver solver(model, trial.labels, trial, window);
  LegTracker offline(model, trial.labels);
  offline.calibrate(trial, window);
  auto out = frames_for(solver);
  FrameResult expected;
  std::size_t compared = 0, apart = 0;
  for (std::size_t f = trial.frame_count / 2; f < trial.frame_count; f += 7) {
    solver.solve(trial.frame(f), out);
    offline.solve(trial.frame(f), expected);
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const LegResult& r = expected.legs[leg];
      ASSERT_EQ(out[leg].status, r.status);
      if (r.status == SolveStatus::InvalidInput) continue;
      ASSERT_EQ(solver.chains()[leg].joints.size(), 4u);  // hip, knee, ankle, toe
      EXPECT_EQ(out[leg].pos[1], r.joints[1]);          // the chain's knee joint
      EXPECT_EQ(out[leg].estimate[1], r.estimated[0]);  // the knee-marker estimate
      EXPECT_FALSE(out[leg].estimate[0].allFinite());   // hip and ankle are the joints themselves
      EXPECT_FALSE(out[leg].estimate[2].allFinite());
      EXPECT_EQ(out[leg].pos[3], r.joints[3]);  // the toe, carried by the foot body
      apart += (r.estimated[0] - r.joints[1]).norm() > 1e-6 ? 1 : 0;
      ++compared;
    }
  }
  EXPECT_GT(compared, 20u);
  EXPECT_GT(apart, 0u);  // the estimate is not just the joint again
}

// The pipeline's dry run before a frame is due (Pipeline::warm): a solver that ran warm() on
// some frame before each solve must publish exactly what one that did not publishes (warm starts,
// the prior's toe velocity, lsq's temporal prior, the last result all put back), for every model
// and algorithm, and warm() allocates nothing.
TEST(LiveCalibration, WarmBeforeEachFrameLeavesEverySolveAsItWas) {
  const Trial trial = walk();
  struct Case {
    const char* model;
    const char* variant;
  };
  for (const Case& m : {Case{"thesis", "prior"}, Case{"thesis", "unconstrained"}, Case{"thesis", "constrained"},
                        Case{"tracked", "auto"}}) {
    for (const char* algorithm : {"fabrik", "ccd", "analytic", "lsq"}) {
      SCOPED_TRACE(std::string(m.model) + " " + m.variant + " " + algorithm);
      ChainConfig config;
      config.markerset = "plugin-gait";
      config.model = m.model;
      config.variant = m.variant;
      config.algorithm = algorithm;
      const LegModelConfig model = setup_for(config, trial).model;
      CalibrationWindow window;
      LegTrackerSolver plain(model, trial.labels, trial, window);
      LegTrackerSolver warmed(model, trial.labels, trial, window);
      auto expected = frames_for(plain);
      auto out = frames_for(warmed);
      auto scratch = frames_for(warmed);
      std::size_t compared = 0, moved = 0;
      for (std::size_t f = trial.frame_count / 2; f + 9 < trial.frame_count; ++f) {
        plain.solve(trial.frame(f), expected);
        {
          test::AllocGuard guard;
          // A frame ahead of this one (what the dry run sees is never the frame to come).
          warmed.warm(trial.frame(f + 9), scratch);
        }
        warmed.solve(trial.frame(f), out);
        for (std::size_t leg = 0; leg < 2; ++leg) {
          ASSERT_EQ(out[leg].status, expected[leg].status) << "frame " << f;
          ASSERT_EQ(out[leg].iterations, expected[leg].iterations) << "frame " << f;
          for (std::size_t j = 0; j < out[leg].joint_count; ++j) {
            ASSERT_EQ(out[leg].pos[j], expected[leg].pos[j]) << "frame " << f << " leg " << leg << " joint " << j;
            const bool both_nan = !out[leg].estimate[j].allFinite() && !expected[leg].estimate[j].allFinite();
            if (!both_nan) {
              ASSERT_EQ(out[leg].estimate[j], expected[leg].estimate[j]);
            }
          }
          // The dry run solved another frame: its scratch differs from what was published.
          moved += (scratch[leg].pos[1] - out[leg].pos[1]).norm() > 1e-4 ? 1 : 0;
          ++compared;
        }
      }
      EXPECT_GT(compared, 100u);
      EXPECT_GT(moved, compared / 2);
    }
  }
}

TEST(LiveCalibration, WarmIsANoOpWhileCalibrating) {
  const Trial trial = walk();
  LegTrackerSolver solver(plugin_gait_model(trial), trial.labels, live_window(0.5, 100.0));
  auto out = frames_for(solver);
  auto scratch = frames_for(solver);
  for (std::size_t f = 0; f < 10; ++f) {
    solver.solve(trial.frame(f), out);
    solver.warm(trial.frame(f + 1), scratch);
  }
  EXPECT_EQ(solver.calibration_frames(), 10u);  // the dry runs added nothing to the window
  EXPECT_FALSE(solver.calibrated());
}

TEST(LiveCalibration, BufferBoundsAreChecked) {
  const Trial trial = walk();
  const LegModelConfig model = plugin_gait_model(trial);
  EXPECT_THROW(LegTrackerSolver(model, trial.labels, live_window(1000.0, 1000.0)), std::invalid_argument);
  // 5 frames: too few to calibrate from
  EXPECT_THROW(LegTrackerSolver(model, trial.labels, live_window(0.005, 1000.0)), std::invalid_argument);
}

TEST(LegSolverSetup, LiveSourceTakesTheCalibrationSecondsOfTheChainSchema) {
  const Trial trial = walk();
  ChainConfig config;
  config.calibration.kind = CalibrationKind::Seconds;
  config.calibration.seconds = 1.5;
  LiveCalibration live;
  live.rate_hz = 100.0;
  std::string description;
  auto solver = make_leg_solver(config, labels_only(trial), &live, description);
  auto* tracker = dynamic_cast<LegTrackerSolver*>(solver.get());
  ASSERT_NE(tracker, nullptr);
  EXPECT_EQ(tracker->calibration_frames_needed(), 150U);
  EXPECT_FALSE(tracker->calibrated());
  EXPECT_EQ(description.rfind("plugin-gait", 0), 0U) << description;
}

TEST(LegSolverSetup, PerJointConstraintsAndExplicitChainsAreAccepted) {
  const Trial trial = walk();
  ChainConfig config;
  config.variant = "constrained";
  config.left = ChainSpec{{JointRef{std::nullopt, "LASI"}, JointRef{std::nullopt, "LKNE"},
                           JointRef{std::nullopt, "LHEE"}, JointRef{std::nullopt, "LTOE"}},
                          {JointConstraint{JointRef{std::nullopt, "LKNE"}, 30, 30, 1, 1}}};
  config.right = ChainSpec{{JointRef{std::nullopt, "RASI"}, JointRef{std::nullopt, "RKNE"},
                            JointRef{std::nullopt, "RHEE"}, JointRef{std::nullopt, "RTOE"}},
                           {}};
  std::string description;
  auto solver = make_leg_solver(config, trial, nullptr, description);
  EXPECT_EQ(description, "explicit");
  EXPECT_EQ(solver->chains()[0].joints, (std::vector<std::string>{"LASI", "LKNE", "LHEE", "LTOE"}));
  auto out = frames_for(*solver);
  solver->solve(trial.frame(200), out);
  EXPECT_NE(out[0].status, SolveStatus::InvalidInput);
  // A constraint on a joint outside the chain is a ConfigError naming the schema path.
  config.left->constraints = {JointConstraint{JointRef{std::nullopt, "RKNE"}, 10, 10, 10, 10}};
  try {
    (void)make_leg_solver(config, trial, nullptr, description);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/chains/left/constraints"), std::string::npos) << e.what();
  }
}

TEST(LegSolverSetup, HeelLessRecordingSolvesWithNoChainFlags) {
  // A Plug-in Gait recording without heel markers, replayed with the default config (model auto,
  // markerset auto) as legikd's app does: the heel-less hip -> knee -> ankle -> toe chain.
  Trial trial = walk();
  for (std::string& l : trial.labels) {
    if (l == "LHEE" || l == "RHEE") l = "X" + l;
  }
  std::string why;
  const ChainConfig config = resolve_model(ChainConfig{}, trial.labels, &why);
  EXPECT_EQ(config.model, "thesis") << why;
  EXPECT_EQ(config.variant, "prior") << why;
  std::string description;
  auto solver = make_leg_solver(config, trial, nullptr, description);
  EXPECT_EQ(description.rfind("plug-in-gait-no-heel", 0), 0U) << description;
  const ChainInfo& left = solver->chains()[0];
  EXPECT_EQ(left.markerset, "plug-in-gait-no-heel");
  // The regressed hip centre is no marker: published as "<chain>.hip", with no measurement.
  EXPECT_EQ(left.joints, (std::vector<std::string>{"left.hip", "LKNE", "LANK", "LTOE"}));
  StreamInfo info;
  info.chains = solver->chains();
  EXPECT_NE(hello_message(info, "legikd test").find(R"("markerset":"plug-in-gait-no-heel")"), std::string::npos);
  auto out = frames_for(*solver);
  std::size_t solved = 0;
  {
    test::AllocGuard guard;
    for (std::size_t f = trial.frame_count / 2; f < trial.frame_count; ++f) {
      solver->solve(trial.frame(f), out);
      if (out[0].status != SolveStatus::InvalidInput && out[1].status != SolveStatus::InvalidInput) ++solved;
    }
    EXPECT_EQ(guard.count(), 0U);
  }
  EXPECT_EQ(solved, trial.frame_count - trial.frame_count / 2);
  // The knee joint is measured against LKNE (synthetic markers: within a few millimetres).
  ASSERT_TRUE(all_finite(out[0].measured[1]));
  EXPECT_LT((out[0].pos[1] - out[0].measured[1]).norm(), 0.02);
  EXPECT_FALSE(all_finite(out[0].measured[0]));  // the hip centre has no marker
}

TEST(LegSolverSetup, MissingCalibrationTrialNamesTheFile) {
  const Trial trial = walk();
  ChainConfig config;
  config.calibration.kind = CalibrationKind::Trial;
  config.calibration.trial = "/nonexistent/static.c3d";
  std::string description;
  try {
    (void)make_leg_solver(config, trial, nullptr, description);
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/static.c3d"), std::string::npos) << e.what();
  }
}

TEST(LegSetup, SchemaMarkerSetNamesMapToPresets) {
  EXPECT_EQ(preset_name("plugin-gait"), "plug-in-gait");
  EXPECT_EQ(preset_name("optitrack-baseline"), "optitrack");
  EXPECT_EQ(preset_name("rizzoli"), "rizzoli");
  EXPECT_EQ(schema_markerset_name("plug-in-gait"), "plugin-gait");
  EXPECT_EQ(schema_markerset_name("optitrack"), "optitrack-baseline");
  for (const auto& name : markerset_names()) {
    if (name == "auto") continue;
    EXPECT_NO_THROW((void)marker_set_preset(preset_name(std::string(name)))) << name;
    EXPECT_EQ(schema_markerset_name(preset_name(std::string(name))), name);
  }
}

}  // namespace
}  // namespace legik::server
