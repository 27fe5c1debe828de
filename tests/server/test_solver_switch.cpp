#include "server/solver_switch.hpp"

#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/chain_config.hpp"
#include "server/leg_solver_setup.hpp"
#include "server/source_trial.hpp"

namespace legik::server {
namespace {

// The real leg models on the bundled synthetic trial, as legikd builds them.
class SolverSwitchTest : public ::testing::Test {
 protected:
  SolverSwitchTest() : trial_(make_source_trial(SourceConfig{})) {}

  std::unique_ptr<FrameSolver> build(const std::string& algorithm, const std::string& variant) {
    ChainConfig c;
    c.algorithm = algorithm;
    c.variant = variant;
    std::string unused;
    ++built_;
    return make_leg_solver(c, trial_, nullptr, unused);
  }

  //! No minimum interval between switches unless asked (RateLimitsSwitchesAcrossClients).
  SwitchableSolver make(std::chrono::milliseconds min_interval = std::chrono::milliseconds(0)) {
    return SwitchableSolver([this](const std::string& a, const std::string& v) { return build(a, v); },
                            build("fabrik", "unconstrained"), min_interval);
  }

  // Solves frame `k` of the trial; returns the chains' solved joints.
  std::vector<ChainFrame> solve(SwitchableSolver& s, std::size_t k) {
    std::vector<ChainFrame> out(s.chains().size());
    s.solve(trial_.frame(k), out);
    return out;
  }

  Trial trial_;
  int built_ = 0;
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST_F(SolverSwitchTest, SwitchesTheAlgorithmAndTellsTheApp) {
  SwitchableSolver s = make();
  int switched = 0;
  s.on_switched([&] { ++switched; });
  const auto reply = nlohmann::json::parse(s.set_algorithm({{"op", "set_algorithm"}, {"algorithm", "ccd"}}));
  EXPECT_EQ(reply["op"], "algorithms");
  EXPECT_EQ(reply["chains"][0]["algorithm"], "ccd");
  EXPECT_EQ(reply["chains"][1]["variant"], "unconstrained");
  EXPECT_EQ(switched, 1);
  for (const ChainInfo& c : s.chains()) EXPECT_EQ(c.algorithm, "ccd");
  const auto out = solve(s, 10);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].status, SolveStatus::Converged);
}

TEST_F(SolverSwitchTest, TheNewAlgorithmSolvesDifferently) {
  SwitchableSolver s = make();
  const auto fabrik = solve(s, 50);
  (void)s.set_algorithm({{"variant", "constrained"}});
  EXPECT_EQ(s.chains()[0].variant, "constrained");
  EXPECT_EQ(s.chains()[0].algorithm, "fabrik");  // kept when not named
  (void)s.set_algorithm({{"algorithm", "lsq"}});
  const auto lsq = solve(s, 50);
  EXPECT_EQ(s.chains()[0].variant, "constrained");
  double diff = 0.0;
  for (std::size_t j = 0; j < fabrik[0].joint_count; ++j) diff += (fabrik[0].pos[j] - lsq[0].pos[j]).norm();
  EXPECT_GT(diff, 0.0) << "lsq with limits gave exactly fabrik's unconstrained pose";
}

// A switch rebuilds and recalibrates the model on the server thread: a flood of them (from any
// number of clients) is refused with rate_limited, without a rebuild, until the interval passed.
TEST_F(SolverSwitchTest, RateLimitsSwitches) {
  SwitchableSolver s = make(std::chrono::milliseconds(300));
  (void)s.set_algorithm({{"algorithm", "ccd"}});
  const int before = built_;
  Subscription sub = default_subscription(StreamInfo{});
  const ClientReply r = handle_client_message(R"({"op":"set_algorithm","algorithm":"lsq"})", StreamInfo{}, nullptr,
                                              sub, &s);
  EXPECT_TRUE(r.rate_limited);
  const auto j = nlohmann::json::parse(r.text);
  EXPECT_EQ(j["code"], "rate_limited");
  EXPECT_NE(j["message"].get<std::string>().find("the next set_algorithm is accepted in"), std::string::npos) << r.text;
  ASSERT_TRUE(s.next_switch().has_value());
  EXPECT_GE(*s.next_switch() - std::chrono::steady_clock::now(), std::chrono::milliseconds(200))
      << "at least the minimum interval (300 ms) after the switch";
  EXPECT_EQ(built_, before) << "a refused switch must not rebuild the model";
  EXPECT_EQ(s.chains()[0].algorithm, "ccd");
  std::this_thread::sleep_until(*s.next_switch() + std::chrono::milliseconds(5));
  (void)s.set_algorithm({{"algorithm", "lsq"}});
  EXPECT_EQ(s.chains()[0].algorithm, "lsq");
}

TEST_F(SolverSwitchTest, UnknownNamesAreErrorsAndKeepTheSolver) {
  SwitchableSolver s = make();
  const int before = built_;
  EXPECT_EQ(message_of([&] { (void)s.set_algorithm({{"algorithm", "magic"}}); }),
            "unknown algorithm 'magic' (expected one of: fabrik, analytic, ccd, lsq)");
  EXPECT_EQ(message_of([&] { (void)s.set_algorithm({{"variant", "wobbly"}}); }),
            "unknown variant 'wobbly' (expected one of: unconstrained, sacrum, constrained, prior)");
  EXPECT_EQ(message_of([&] { (void)s.set_algorithm({{"algorithm", 3}}); }), "'algorithm' must be a string");
  EXPECT_EQ(message_of([&] { (void)s.set_algorithm({{"op", "set_algorithm"}}); }),
            "set_algorithm needs 'algorithm' or 'variant'");
  EXPECT_EQ(built_, before) << "a bad request must not rebuild the model";
  EXPECT_EQ(s.chains()[0].algorithm, "fabrik");
}

TEST_F(SolverSwitchTest, ASwitchThatChangesTheJointsIsRefused) {
  SwitchableSolver s = make();
  const auto joints = s.chains()[0].joints;
  // The sacrum variant starts both chains at the waist midpoint: joint 0 is no longer LASI.
  EXPECT_EQ(message_of([&] { (void)s.set_algorithm({{"variant", "sacrum"}}); }),
            "switching to fabrik/sacrum would change the chains' joints; restart legikd with it instead");
  EXPECT_EQ(s.chains()[0].joints, joints);
  EXPECT_EQ(s.chains()[0].variant, "unconstrained");
}

TEST_F(SolverSwitchTest, AFactoryErrorIsReportedWithTheTarget) {
  SwitchableSolver s([](const std::string&, const std::string&) -> std::unique_ptr<FrameSolver> {
    throw std::invalid_argument("calibration window too short");
  }, build("fabrik", "unconstrained"));
  EXPECT_EQ(message_of([&] { (void)s.set_algorithm({{"algorithm", "ccd"}}); }),
            "cannot switch to ccd/unconstrained: calibration window too short");
  EXPECT_EQ(s.chains()[0].algorithm, "fabrik");
}

TEST_F(SolverSwitchTest, AlgorithmsListsTheChainsAndTheNames) {
  const SwitchableSolver s = make();
  const auto j = nlohmann::json::parse(s.algorithms());
  EXPECT_EQ(j["chains"].size(), 2u);
  EXPECT_EQ(j["chains"][0]["name"], "left");
  EXPECT_EQ(j["chains"][0]["model"], "thesis");
  EXPECT_EQ(j["algorithms"], nlohmann::json::parse(R"(["fabrik","analytic","ccd","lsq"])"));
  EXPECT_EQ(j["variants"].size(), 4u);
}

}  // namespace
}  // namespace legik::server
