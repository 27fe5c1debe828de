// `legik solve` end to end: the binary on the bundled synthetic sample and on a real trial.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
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
  const auto r = run_cli({"solve", file.string(), (dir / "out.c3d").string(), "--model", "thesis", "--results",
                          (dir / "res").string()});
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

//! summary.json's calibrated segment lengths ({name: metres}).
std::map<std::string, double> calibrated_lengths(const nlohmann::json& summary) {
  std::map<std::string, double> out;
  for (const auto& [name, s] : summary["segments"].items()) out[name] = s["calibrated_length_m"].get<double>();
  return out;
}

// No model flag: the most accurate model the labels allow (the tracked model on full Plug-in Gait),
// and the choice is printed; --model thesis is still the thesis's own unconstrained run.
TEST(CliSolve, NoModelFlagRunsTheTrackedModelWhereItsMarkersExist) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = data / "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d";
  const auto dir = test::scratch_dir("cli_solve_auto");
  const auto r = run_cli({"solve", file.string(), (dir / "out.c3d").string(), "--results", (dir / "auto").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("model auto: tracked"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "auto" / "summary.json"));
  EXPECT_EQ(j["model"], "tracked");
  // The C3D holds the corrected knee-marker estimate the metrics measure: its distance from
  // LKNE over the evaluated frames is the summary's left.knee_marker error.
  const Trial solved = to_trial(read_c3d(dir / "out.c3d"));
  ASSERT_TRUE(solved.find("LKNE_est_fabrik").has_value());
  ASSERT_TRUE(solved.find("LKNE_fabrik").has_value()) << "the chain's knee joint is kept";
  const std::size_t est = *solved.find("LKNE_est_fabrik");
  const std::size_t lkne = *solved.find("LKNE");
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t f = j["first_evaluated_frame"].get<std::size_t>(); f < solved.frame_count; ++f) {
    const Marker a = solved.frame(f)[est];
    const Marker b = solved.frame(f)[lkne];
    if (!a.valid() || !b.valid()) continue;
    sum += std::hypot(a.x - b.x, a.y - b.y, a.z - b.z);
    ++n;
  }
  ASSERT_GT(n, 100u);
  EXPECT_NEAR(sum / static_cast<double>(n), j["joints"]["left.knee_marker"]["magnitude_m"]["mean"].get<double>(), 5e-4);
  const auto t = run_cli({"solve", file.string(), (dir / "thesis.c3d").string(), "--model", "thesis", "--results",
                          (dir / "thesis").string(), "--quiet"});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto thesis = nlohmann::json::parse(test::read_file(dir / "thesis" / "summary.json"));
  EXPECT_EQ(thesis["model"], "thesis");
  EXPECT_EQ(thesis["variant"], "unconstrained");
  const auto p = run_cli({"solve", file.string(), (dir / "prior.c3d").string(), "-s", "--results",
                          (dir / "sacrum").string(), "--quiet"});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir / "sacrum" / "summary.json"))["variant"], "sacrum")
      << "a thesis variant flag selects the thesis model";
}

// Segment clusters and no knee marker (CAST): no flags give the cluster model, and summary.json and
// stderr say how its joint centres were calibrated.
TEST(CliSolve, NoModelFlagRunsTheClusterModelOnSegmentClusters) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = data / "c3d/c3dorg/sample26/Walking_Hybrid_1_1.c3d";
  const auto dir = test::scratch_dir("cli_solve_cluster");
  const auto r = run_cli({"solve", file.string(), (dir / "out.c3d").string(), "--results", (dir / "res").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"markerset auto: picked cast", "model auto: cluster", "calibration: left hip: regression"}) {
    EXPECT_NE(r.err.find(s), std::string::npos) << s << "\n" << r.err;
  }
  const auto j = nlohmann::json::parse(test::read_file(dir / "res" / "summary.json"));
  EXPECT_EQ(j["model"], "cluster");
  EXPECT_EQ(j["markerset"], "cast");
  EXPECT_NE(j["calibration_note"].get<std::string>().find("knee: SARA axis"), std::string::npos) << j["calibration_note"];
  for (const char* p : {"left.hip", "left.knee", "left.knee_shank", "right.ankle", "right.ankle_foot"}) {
    EXPECT_GT(j["joints"][p]["magnitude_m"]["count"].get<std::size_t>(), 100u) << p;
  }
  EXPECT_LE(j["segment_dev_max_m"].get<double>(), 1e-9);
  const C3dFile in = read_c3d(file);
  EXPECT_EQ(read_c3d(dir / "out.c3d").point_count, in.point_count + 8);  // hip, knee, ankle, toe per leg
}

TEST(CliSolve, CalibrationTrialCalibratesAndEveryFrameIsEvaluated) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto cal = data / "c3d/btk/PiG/PiG_Calibration-FlatFoot-Full.c3d";
  const auto walk = data / "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d";
  const auto dir = test::scratch_dir("cli_solve_caltrial");
  const auto solve = [&](const std::filesystem::path& in, const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args{"solve", in.string(), (dir / (name + ".c3d")).string(), "--results",
                                  (dir / name).string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(test::read_file(dir / name / "summary.json"));
  };
  const auto with_cal = solve(walk, "with_cal", {"--model", "thesis", "--calibration-trial", cal.string()});
  const auto cal_alone = solve(cal, "cal_alone", {"--model", "thesis"});
  const auto walk_alone = solve(walk, "walk_alone", {"--model", "thesis"});
  // The lengths are the calibration trial's own (same default window over that file), not the walk's.
  const auto lengths = calibrated_lengths(with_cal);
  ASSERT_EQ(lengths.size(), 6u);
  EXPECT_EQ(lengths, calibrated_lengths(cal_alone));
  double largest_difference = 0.0;
  for (const auto& [name, length] : calibrated_lengths(walk_alone)) {
    largest_difference = std::max(largest_difference, std::abs(length - lengths.at(name)));
  }
  EXPECT_GT(largest_difference, 1e-4);
  EXPECT_GT(walk_alone["first_evaluated_frame"].get<std::size_t>(), 0u);
  // No frame of the solved walk calibrates: every one is evaluated, in the JSON and in delta.csv.
  const C3dFile in = read_c3d(walk);
  EXPECT_EQ(with_cal["first_evaluated_frame"], 0);
  EXPECT_EQ(with_cal["frames_evaluated"], in.frame_count);
  EXPECT_EQ(with_cal["frames_total"], in.frame_count);
  const auto delta = lines(test::read_file(dir / "with_cal" / "delta.csv"));
  ASSERT_EQ(delta.size(), 1 + in.frame_count * 4);  // knee and heel of each leg, every frame
  for (std::size_t i = 1; i < delta.size(); ++i) {
    const std::string& row = delta[i];
    const auto first = row.find(',');
    const auto second = row.find(',', first + 1);
    ASSERT_EQ(row.substr(0, first), std::to_string((i - 1) / 4)) << row;
    ASSERT_EQ(row.substr(second + 1, 2), "1,") << row;
  }
}

TEST(CliSolve, EveryOutputIsFsyncedBeforeItsRename) {
  if (std::system("strace -V >/dev/null 2>&1") != 0) GTEST_SKIP() << "strace is not installed";
  const auto dir = test::scratch_dir("cli_solve_fsync");
  const auto trace = dir / "trace.txt";
  // LeakSanitizer cannot run under ptrace: an ASan build of legik traced by strace keeps ASan
  // and UBSan but leaves the leak check to the other tests.
  const std::string cmd = "ASAN_OPTIONS=\"${ASAN_OPTIONS:-}:detect_leaks=0\" strace -f -y -qq -e trace=fsync,rename -o '" + trace.string() + "' '" +
                          test::cli_path().string() + "' solve '" + kSample + "' '" + (dir / "out.c3d").string() +
                          "' '" + kLeft + "' '" + kRight + "' --results '" + (dir / "res").string() +
                          "' --report '" + (dir / "r.html").string() + "' --quiet >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto calls = lines(test::read_file(trace));
  std::vector<std::string> renamed;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    const auto at = calls[i].find("rename(\"");
    if (at == std::string::npos) continue;
    const auto start = at + 8;
    const std::string temp = calls[i].substr(start, calls[i].find('"', start) - start);
    renamed.push_back(temp);
    const bool synced = std::any_of(calls.begin(), calls.begin() + static_cast<std::ptrdiff_t>(i),
                                    [&](const std::string& c) {
                                      return c.find("fsync(") != std::string::npos &&
                                             c.find(temp + ">") != std::string::npos;
                                    });
    EXPECT_TRUE(synced) << temp << " renamed without an fsync before";
  }
  EXPECT_EQ(renamed.size(), 6u);  // out.c3d, the four results, the report
}

}  // namespace
}  // namespace legik
