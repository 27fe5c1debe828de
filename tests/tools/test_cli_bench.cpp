// `legik bench`: the leaderboard over model × variant × algorithm, in a deterministic order.
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/run_cli.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

const std::string kSample = LEGIK_SAMPLE_TRIAL;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

//! Everything but the timings, which differ from run to run.
nlohmann::json without_timings(nlohmann::json j) {
  for (auto& r : j["results"]) r.erase("solve_us");
  return j;
}

TEST(CliBench, JsonHasExactlyTheDocumentedShapeInRunOrder) {
  const auto r = test::run_cli({"bench", kSample, "--models", "thesis", "--variants", "unconstrained,sacrum",
                                "--algorithms", "fabrik", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 1u);
  ASSERT_EQ(j["results"].size(), 2u);
  EXPECT_EQ(j["results"][0]["variant"], "unconstrained");
  EXPECT_EQ(j["results"][1]["variant"], "sacrum");
  std::vector<std::string> keys;
  for (const auto& [k, v] : j["results"][0].items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"algorithm", "file", "frames_evaluated", "frames_solved", "frames_total",
                                            "iterations", "joints", "model", "segment_dev_max_m", "solve_us",
                                            "subject", "variant"}));
  const auto& res = j["results"][0];
  EXPECT_EQ(res["file"], kSample);
  EXPECT_EQ(res["subject"], "");  // the synthetic sample declares no subject and has no prefixes
  EXPECT_EQ(res["model"], "thesis");
  EXPECT_EQ(res["algorithm"], "fabrik");
  EXPECT_EQ(res["frames_total"], 2000);
  EXPECT_LE(res["frames_solved"].get<int>(), res["frames_evaluated"].get<int>());
  for (const char* joint : {"LKNE", "LHEE", "RKNE", "RHEE"}) {
    ASSERT_TRUE(res["joints"].contains(joint)) << joint;
    for (const char* k : {"mean_m", "p95_m", "max_m", "rmse_m"}) EXPECT_TRUE(res["joints"][joint].contains(k)) << k;
    EXPECT_LE(res["joints"][joint]["mean_m"].get<double>(), res["joints"][joint]["max_m"].get<double>());
  }
  for (const char* k : {"solve_us", "iterations"}) {
    EXPECT_TRUE(res[k].contains("p50") && res[k].contains("p99")) << k;
  }
}

// Two files on the two cores, every thesis variant: a 5-s walk is as good a witness as the 20-s
// sample (a quarter of the work, which matters under the sanitizers).
TEST(CliBench, ParallelRunsGiveTheSameResultsEveryTime) {
  const std::string walk = (test::scratch_dir("cli_bench_parallel") / "walk5s.c3d").string();
  const auto synth = test::run_cli({"synth", walk, "--seconds", "5", "--noise-mm", "1", "--seed", "7"});
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  const std::vector<std::string> args{"bench", walk, walk, "--models", "thesis", "--algorithms", "fabrik", "--json"};
  const auto a = test::run_cli(args);
  const auto b = test::run_cli(args);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto ja = nlohmann::json::parse(a.out);
  EXPECT_EQ(ja["results"].size(), 8u);  // 2 files x 4 variants
  EXPECT_EQ(without_timings(ja), without_timings(nlohmann::json::parse(b.out)));
  // --jobs 1 --repeat 2 (the leaderboard's timing run: one run at a time, each frame timed by its
  // faster solve) gives the same results in the same order.
  std::vector<std::string> serial = args;
  serial.insert(serial.end(), {"--jobs", "1", "--repeat", "2"});
  const auto c = test::run_cli(serial);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(without_timings(ja), without_timings(nlohmann::json::parse(c.out)));
}

TEST(CliBench, MarkdownLeaderboardHasOneRowPerRun) {
  const auto r = test::run_cli({"bench", kSample, "--models", "thesis", "--algorithms", "fabrik"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = lines(r.out);
  ASSERT_EQ(rows.size(), 2u + 4u);
  EXPECT_EQ(rows[0], "| file | model | variant | algorithm | knee mean / p95 / max (cm) | heel mean / p95 / max (cm) "
                     "| max segment dev (µm) | solve p50 / p99 (µs/frame) | iterations p50 / p99 | frames solved / "
                     "total |");
  EXPECT_EQ(rows[2].rfind("| synthetic_walk.c3d | thesis | ", 0), 0u) << rows[2];
  EXPECT_NE(rows[2].find(" / 2000 |"), std::string::npos) << rows[2];
}

TEST(CliBench, BadOptionsExitTwo) {
  auto r = test::run_cli({"bench", kSample, "--models", "skeleton"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--models"), std::string::npos) << r.err;
  r = test::run_cli({"bench", kSample, "--jobs", "-1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--jobs"), std::string::npos) << r.err;
  r = test::run_cli({"bench", kSample, "--repeat", "0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--repeat"), std::string::npos) << r.err;
  r = test::run_cli({"bench", kSample, "--joints-left={LASI,LKNE}", "--joints-right={RASI;RKNE;RHEE;RTOE}"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("legik: --joints-left: expected ';' between joints", 0), 0u) << r.err;
}

TEST(CliBench, RealGaitTrialRunsEveryApplicableModel) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = data / "c3d/btk/PiG/PiG_Motion3_FF.c3d";
  const auto r = test::run_cli({"bench", file.string(), "--algorithms", "fabrik", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  std::vector<std::string> runs;
  for (const auto& res : j["results"]) runs.push_back(res["model"].get<std::string>() + "/" + res["variant"].get<std::string>());
  EXPECT_EQ(runs, (std::vector<std::string>{"thesis/unconstrained", "thesis/sacrum", "thesis/constrained",
                                            "thesis/prior", "tracked/-"}));
}

}  // namespace
}  // namespace legik
