// `legik solve` end to end: the binary on the bundled synthetic sample and on a real trial.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "protocol/c3d_file.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

using test::run_cli;

const std::string kSample = LEGIK_SAMPLE_TRIAL;
const std::string kLeft = "--joints-left={LASI;LKNE;LHEE;LTOE}";
const std::string kRight = "--joints-right={RASI;RKNE;RHEE;RTOE}";

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(CliSolve, WritesEveryOutputForTheSample) {
  const auto dir = test::scratch_dir("cli_solve_sample");
  const auto r = run_cli({"solve", kSample, (dir / "out.c3d").string(), kLeft, kRight, "--calibration-frames", "100",
                          "--results", (dir / "res").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
  const C3dFile in = read_c3d(kSample);
  const auto delta = lines(test::read_file(dir / "res" / "delta.csv"));
  const auto distances = lines(test::read_file(dir / "res" / "distances.csv"));
  // Two compared points (knee, heel) per leg, one row each per frame, plus the header.
  EXPECT_EQ(delta.size(), 1 + in.frame_count * 4);
  EXPECT_EQ(delta[0], "frame,time_s,evaluated,joint,marker,measured_x,measured_y,measured_z,solved_x,solved_y,"
                      "solved_z,delta_x,delta_y,delta_z,delta_m");
  EXPECT_EQ(distances.size(), 1 + in.frame_count);
  EXPECT_EQ(distances[0], "frame,time_s,evaluated,left.origin-knee,left.knee-heel,left.heel-toe,right.origin-knee,"
                          "right.knee-heel,right.heel-toe");
  const auto summary_csv = lines(test::read_file(dir / "res" / "summary.csv"));
  EXPECT_EQ(summary_csv[0], "kind,name,marker,quantity,unit,count,min,max,mean,median,std,var,rmse,p95,p99");
  const auto j = nlohmann::json::parse(test::read_file(dir / "res" / "summary.json"));
  for (const char* key : {"file", "markerset", "model", "variant", "algorithm", "frames_total", "frames_evaluated",
                          "frames_solved", "first_evaluated_frame", "joints", "segments", "segment_dev_max_m",
                          "iterations", "solve_us"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames_total"], in.frame_count);
  EXPECT_EQ(j["first_evaluated_frame"].get<std::size_t>() + j["frames_evaluated"].get<std::size_t>(), in.frame_count);
  EXPECT_EQ(j["joints"]["left.knee"]["marker"], "LKNE");
  for (const char* stat : {"min", "max", "mean", "median", "std", "var", "rmse", "p95"}) {
    EXPECT_TRUE(j["joints"]["left.knee"]["magnitude_m"].contains(stat)) << stat;
    EXPECT_TRUE(j["joints"]["left.heel"]["abs_z_m"].contains(stat)) << stat;
  }
  EXPECT_TRUE(j["solve_us"].contains("p50") && j["solve_us"].contains("p99"));
}

TEST(CliSolve, OutputC3dKeepsTheInputAndAddsTheSolvedJoints) {
  const auto dir = test::scratch_dir("cli_solve_c3d");
  const auto r = run_cli({"solve", kSample, (dir / "out.c3d").string(), kLeft, kRight, "--algorithm", "fabrik",
                          "--results", (dir / "res").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const C3dFile in = read_c3d(kSample);
  const C3dFile out = read_c3d(dir / "out.c3d");
  ASSERT_EQ(out.frame_count, in.frame_count);
  ASSERT_EQ(out.point_count, in.point_count + 8);
  const auto labels = out.point_labels();
  const auto in_labels = in.point_labels();
  EXPECT_TRUE(std::equal(in_labels.begin(), in_labels.end(), labels.begin()));
  for (const char* l : {"LASI_fabrik", "LKNE_fabrik", "LHEE_fabrik", "LTOE_fabrik", "RKNE_fabrik", "RTOE_fabrik"}) {
    EXPECT_NE(std::find(labels.begin(), labels.end(), l), labels.end()) << l;
  }
  // The original points are unchanged; the solved knee is near the measured knee.
  const Trial t = to_trial(out);
  const auto lkne = *t.find("LKNE");
  const auto solved = *t.find("LKNE_fabrik");
  const std::size_t k = in.frame_count - 1;
  EXPECT_NEAR(out.sample(k, lkne).x, in.sample(k, lkne).x, 1e-3);
  ASSERT_TRUE(t.frame(k)[solved].valid());
  const Marker a = t.frame(k)[solved];
  const Marker b = t.frame(k)[lkne];
  EXPECT_LT(std::hypot(a.x - b.x, a.y - b.y, a.z - b.z), 0.5);
}

TEST(CliSolve, KeepsTheChainOrderAsGivenWithIndicesOrLabels) {
  const auto dir = test::scratch_dir("cli_solve_order");
  const Trial t = to_trial(read_c3d(kSample));
  const auto idx = [&](const char* l) { return std::to_string(*t.find(l)); };
  // Reversed left chain, given by point index: toe is the root, the knee role goes to LHEE.
  const std::string left = "--joints-left={" + idx("LTOE") + ";" + idx("LHEE") + ";" + idx("LKNE") + ";" + idx("LASI") + "}";
  const auto r = run_cli({"solve", kSample, (dir / "out.c3d").string(), left, kRight, "--results",
                          (dir / "res").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto delta = lines(test::read_file(dir / "res" / "delta.csv"));
  EXPECT_NE(delta[1].find(",left.knee,LHEE,"), std::string::npos) << delta[1];
  EXPECT_NE(delta[2].find(",left.heel,LKNE,"), std::string::npos) << delta[2];
}

TEST(CliSolve, TestRunUsesTheBundledSample) {
  const auto dir = test::scratch_dir("cli_solve_t");
  const auto r = run_cli({"solve", "-t"}, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("synthetic_walk.c3d -> result/synthetic_walk_test.c3d"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "result" / "synthetic_walk_test.c3d"));
  EXPECT_TRUE(std::filesystem::exists(dir / "result" / "delta.csv"));
}

TEST(CliSolve, DocumentedConfigRunsTheConstrainedVariant) {
  const auto dir = test::scratch_dir("cli_solve_config");
  const auto r = run_cli({"solve", kSample, (dir / "out.c3d").string(), "--config",
                          std::string(LEGIK_SOURCE_DIR) + "/config/examples/lower_body.json", "--results",
                          (dir / "res").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "res" / "summary.json"));
  EXPECT_EQ(j["variant"], "constrained");
  EXPECT_EQ(j["first_evaluated_frame"], 20);
}

TEST(CliSolve, RealTrialAutoDetectsTheMarkerSetAndKeepsAnalogs) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = data / "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d";
  const auto dir = test::scratch_dir("cli_solve_real");
  const auto r = run_cli({"solve", file.string(), (dir / "out.c3d").string(), "--results", (dir / "res").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("markerset auto: picked plugin-gait"), std::string::npos) << r.err;
  const C3dFile in = read_c3d(file);
  const C3dFile out = read_c3d(dir / "out.c3d");
  EXPECT_EQ(out.point_count, in.point_count + 8);
  EXPECT_EQ(out.analog_channels(), in.analog_channels());
  ASSERT_EQ(out.analog.size(), in.analog.size());
  EXPECT_TRUE(std::equal(in.analog.begin(), in.analog.end(), out.analog.begin()));
  EXPECT_EQ(lines(test::read_file(dir / "res" / "distances.csv")).size(), 1 + in.frame_count);
}

TEST(CliSolve, TrcInputGivesAC3dOutput) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = data / "trc/btk/Gait.trc";
  const auto dir = test::scratch_dir("cli_solve_trc");
  const auto r = run_cli({"solve", file.string(), (dir / "out.c3d").string(), "--results", (dir / "res").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("markerset auto: picked codamotion"), std::string::npos) << r.err;
  const Trial in = load_trial(file);
  const C3dFile out = read_c3d(dir / "out.c3d");
  EXPECT_EQ(out.point_count, in.point_count() + 8);
  EXPECT_EQ(out.frame_count, in.frame_count);
}

}  // namespace
}  // namespace legik
