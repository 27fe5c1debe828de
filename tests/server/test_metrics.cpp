#include "server/metrics.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/stream_fixture.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik::server {
namespace {

TEST(LatencyHistogram, QuantilesOfAUniformSpread) {
  LatencyHistogram h;
  for (int i = 1; i <= 1000; ++i) h.record(static_cast<double>(i));  // 1..1000 us
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_DOUBLE_EQ(h.max(), 1000.0);
  EXPECT_DOUBLE_EQ(h.sum(), 500500.0);
  // Bucket interpolation: within the bucket that holds the rank (bounds 1-1.5-2-3-5-7 per decade).
  EXPECT_NEAR(h.quantile(0.5), 500.0, 1.0);
  EXPECT_GE(h.quantile(0.99), 700.0);
  EXPECT_LE(h.quantile(0.99), 1000.0);
  EXPECT_DOUBLE_EQ(h.quantile(1.0), 1000.0);
}

TEST(LatencyHistogram, EmptyAndOutOfRange) {
  LatencyHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0.0);
  h.record(-5.0);             // clamped to 0
  h.record(1e12);             // overflow bucket
  EXPECT_EQ(h.bucket_count(0), 1u);
  EXPECT_EQ(h.bucket_count(LatencyHistogram::kBuckets - 1), 1u);
  EXPECT_DOUBLE_EQ(h.max(), 1e12);
  EXPECT_TRUE(std::isinf(LatencyHistogram::bound(LatencyHistogram::kBuckets - 1)));
  EXPECT_DOUBLE_EQ(LatencyHistogram::bound(0), 1.0);
  EXPECT_DOUBLE_EQ(LatencyHistogram::bound(6), 10.0);
  EXPECT_DOUBLE_EQ(LatencyHistogram::bound(41), 7e6);
}

TEST(LatencyHistogram, AValueLandsInTheFirstBucketWhoseBoundHoldsIt) {
  LatencyHistogram h;
  h.record(1.0);  // le 1
  h.record(1.2);  // le 1.5
  h.record(3.0);  // le 3
  EXPECT_EQ(h.bucket_count(0), 1u);
  EXPECT_EQ(h.bucket_count(1), 1u);
  EXPECT_EQ(h.bucket_count(3), 1u);
}

TEST(Metrics, PrometheusTextHasCountersAndCumulativeBuckets) {
  Metrics m;
  m.counters.frames_in = 12;
  m.counters.frames_dropped = 2;
  m.counters.clients = 3;
  m.record_latency(2.0, 40.0);
  m.record_latency(4.0, 60.0);
  const ClientStats clients[] = {{7, 10, 1}};
  const std::string text = prometheus_text(m, clients);
  EXPECT_NE(text.find("# TYPE legik_frames_in_total counter\nlegik_frames_in_total 12\n"), std::string::npos);
  EXPECT_NE(text.find("legik_frames_dropped_total 2\n"), std::string::npos);
  EXPECT_NE(text.find("# TYPE legik_clients gauge\nlegik_clients 3\n"), std::string::npos);
  EXPECT_NE(text.find("legik_client_dropped_total{client=\"7\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("legik_client_sent_total{client=\"7\"} 10\n"), std::string::npos);
  EXPECT_NE(text.find("# TYPE legik_solve_seconds histogram\n"), std::string::npos);
  // 2 us and 4 us: one at le=2e-06, both at le=5e-06 and at +Inf.
  EXPECT_NE(text.find("legik_solve_seconds_bucket{le=\"2e-06\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("legik_solve_seconds_bucket{le=\"5e-06\"} 2\n"), std::string::npos);
  EXPECT_NE(text.find("legik_solve_seconds_bucket{le=\"+Inf\"} 2\n"), std::string::npos);
  EXPECT_NE(text.find("legik_solve_seconds_count 2\n"), std::string::npos);
  EXPECT_NE(text.find("legik_total_seconds_sum 0.0001\n"), std::string::npos);
  // Every non-comment line is "name{labels} value".
  std::size_t pos = 0;
  while (pos < text.size()) {
    const auto end = text.find('\n', pos);
    ASSERT_NE(end, std::string::npos) << "text must end with a newline";
    const std::string line = text.substr(pos, end - pos);
    if (line[0] != '#') {
      EXPECT_EQ(std::count(line.begin(), line.end(), ' '), 1) << line;
    }
    pos = end + 1;
  }
}

TEST(Metrics, StatsMessageUsesTheLastCompleteSecond) {
  Metrics m;
  m.counters.frames_in = 5;
  m.counters.clients = 1;
  m.record_latency(3.0, 30.0);
  m.roll_window();
  m.record_latency(1000.0, 1000.0);  // the current second: not in stats yet
  const auto j = nlohmann::json::parse(stats_message(m, {4, 9, 2}));
  EXPECT_EQ(j["op"], "stats");
  EXPECT_EQ(j["frames"]["in"], 5);
  EXPECT_EQ(j["clients"], 1);
  EXPECT_EQ(j["client"]["id"], 4);
  EXPECT_EQ(j["client"]["sent"], 9);
  EXPECT_EQ(j["client"]["dropped"], 2);
  EXPECT_DOUBLE_EQ(j["lat_us"]["solve"]["max"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(j["lat_us"]["total"]["max"].get<double>(), 30.0);
  EXPECT_EQ(j["lat_us"]["total"]["n"], 1);
  for (const char* q : {"p50", "p95", "p99", "max"}) EXPECT_TRUE(j["lat_us"]["solve"].contains(q));
}

// The dashboard's outputs panel and /metrics list every active output with its own counters.
TEST(Metrics, OutputsAreListedWithTheirPacketAndErrorCounts) {
  Metrics m;
  m.counters.vmc_packets = 120;
  m.counters.vmc_errors = 3;
  m.counters.udp_datagrams = 7;
  m.outputs.push_back({"vmc", {"127.0.0.1:39539", "127.0.0.2:39540"}, &m.counters.vmc_packets, &m.counters.vmc_errors});
  m.outputs.push_back({"udp", {"127.0.0.1:9000"}, &m.counters.udp_datagrams, nullptr});
  const auto j = nlohmann::json::parse(stats_message(m, {1, 0, 0}));
  ASSERT_EQ(j["outputs"].size(), 2u);
  EXPECT_EQ(j["outputs"][0]["kind"], "vmc");
  EXPECT_EQ(j["outputs"][0]["targets"][1], "127.0.0.2:39540");
  EXPECT_EQ(j["outputs"][0]["packets"], 120);
  EXPECT_EQ(j["outputs"][0]["errors"], 3);
  EXPECT_EQ(j["outputs"][1]["packets"], 7);
  EXPECT_EQ(j["outputs"][1]["errors"], 0);
  const std::string text = prometheus_text(m, {});
  EXPECT_NE(text.find("legik_output_packets_total{output=\"vmc\"} 120\n"), std::string::npos) << text;
  EXPECT_NE(text.find("legik_output_errors_total{output=\"vmc\"} 3\n"), std::string::npos);
  EXPECT_EQ(text.find("legik_output_errors_total{output=\"udp\"}"), std::string::npos) << "no error counter, no sample";
  EXPECT_TRUE(nlohmann::json::parse(stats_message(Metrics{}, {1, 0, 0}))["outputs"].empty());
}

// Per subject: its state and its chains' solves by status (A: chains 0, 1; B: chains 2, 3).
TEST(Metrics, SubjectsHaveTheirStateAndChainCounts) {
  Metrics m;
  StreamInfo info = test::two_subject_stream();
  m.set_subjects(info);
  std::vector<ChainFrame> chains(4);
  chains[0].status = chains[1].status = SolveStatus::Converged;
  chains[2].status = SolveStatus::Degraded;
  chains[3].status = SolveStatus::InvalidInput;
  for (int k = 0; k < 3; ++k) m.count_subject_chains(chains);
  ASSERT_EQ(m.subjects.size(), 2u);
  EXPECT_EQ(m.subjects[0].converged, 6u);
  EXPECT_EQ(m.subjects[1].degraded, 3u);
  EXPECT_EQ(m.subjects[1].missing_input, 3u);
  std::string text = prometheus_text(m, {});
  EXPECT_NE(text.find("# TYPE legik_subject_state gauge\nlegik_subject_state{subject=\"A\"} 1\n"
                      "legik_subject_state{subject=\"B\"} 0\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("legik_subject_chain_solves_total{subject=\"A\",status=\"converged\"} 6\n"), std::string::npos);
  EXPECT_NE(text.find("legik_subject_chain_solves_total{subject=\"B\",status=\"degraded\"} 3\n"), std::string::npos);
  EXPECT_NE(text.find("legik_subject_chain_solves_total{subject=\"B\",status=\"missing_input\"} 3\n"),
            std::string::npos);
  auto j = nlohmann::json::parse(stats_message(m, {1, 0, 0}));
  ASSERT_EQ(j["subjects"].size(), 2u);
  EXPECT_EQ(j["subjects"][1]["name"], "B");
  EXPECT_EQ(j["subjects"][1]["state"], "calibrating");
  EXPECT_EQ(j["subjects"][1]["chains"]["missing_input"], 3);
  EXPECT_EQ(j["subjects"][0]["chains"]["converged"], 6);

  // A state change allocates nothing; B leaves.
  info.subjects[1].state = SubjectState::Absent;
  std::size_t allocations = 0;
  {
    const test::AllocGuard guard;
    m.set_subjects(info);
    m.count_subject_chains(chains);
    allocations = guard.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_NE(prometheus_text(m, {}).find("legik_subject_state{subject=\"B\"} 2\n"), std::string::npos);

  // A subject added live: the others keep their counts; its chains count from now on.
  info.chains.push_back(info.chains[0]);
  info.chains.back().subject = "C \"x\"";
  info.subjects.push_back({"C \"x\"", {4}, SubjectState::Calibrating, 0});
  m.set_subjects(info);
  chains.resize(5);
  m.count_subject_chains(chains);
  ASSERT_EQ(m.subjects.size(), 3u);
  EXPECT_EQ(m.subjects[0].converged, 10u);
  EXPECT_EQ(m.subjects[2].missing_input, 1u);
  text = prometheus_text(m, {});
  EXPECT_NE(text.find("legik_subject_state{subject=\"C \\\"x\\\"\"} 0\n"), std::string::npos) << text;
}

TEST(Metrics, NoSubjectsNoSeries) {
  Metrics m;
  std::vector<ChainFrame> chains(2);
  m.count_subject_chains(chains);  // before set_subjects: nothing to count
  const std::string text = prometheus_text(m, {});
  EXPECT_NE(text.find("# TYPE legik_subject_state gauge\n"), std::string::npos);
  EXPECT_EQ(text.find("legik_subject_state{"), std::string::npos);
  EXPECT_TRUE(nlohmann::json::parse(stats_message(m, {1, 0, 0}))["subjects"].empty());
}

TEST(Metrics, StatusLineReportsPerSecondRates) {
  Metrics m;
  const Counters before = m.counters;
  m.counters.frames_in = 120;
  m.counters.frames_solved = 120;
  const std::string line = status_line(m, before);
  EXPECT_NE(line.find("in 120/s solved 120/s"), std::string::npos) << line;
  // Over a 5 s status interval the counts are divided by 5 (a 100 Hz source is 100/s, not 500/s).
  m.counters.frames_in = 500;
  const std::string five = status_line(m, before, 5.0);
  EXPECT_NE(five.find("in 100/s solved 24/s"), std::string::npos) << five;
}

}  // namespace
}  // namespace legik::server
