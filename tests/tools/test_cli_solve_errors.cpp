// `legik solve` bad input: every case exits 2 with one line on stderr and leaves no output.
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

const std::string kSample = LEGIK_SAMPLE_TRIAL;
const std::string kLeft = "--joints-left={LASI;LKNE;LHEE;LTOE}";
const std::string kRight = "--joints-right={RASI;RKNE;RHEE;RTOE}";

//! Runs solve on the sample with `extra` options; expects exit 2, exactly `message` as the one
//! line on stderr (after "legik: "), and no output file.
void expect_rejected(const std::string& name, std::vector<std::string> extra, const std::string& message,
                     const std::string& input = kSample) {
  SCOPED_TRACE(name);
  const auto dir = test::scratch_dir("cli_err_" + name);
  std::vector<std::string> args{"solve", input, (dir / "out.c3d").string(), "--results", (dir / "res").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = test::run_cli(args);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "legik: " + message + "\n");
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(std::filesystem::exists(dir / "out.c3d"));
  EXPECT_FALSE(std::filesystem::exists(dir / "res" / "delta.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "res" / "summary.json"));
}

TEST(CliSolveErrors, UnknownLabel) {
  expect_rejected("label", {"--joints-left={LASI;LKNX;LHEE;LTOE}", kRight},
                  "--joints-left: unknown joint \"LKNX\": no point with this label in " + kSample +
                      " (`legik inspect` lists them)");
}

TEST(CliSolveErrors, IndexOutOfRange) {
  const auto points = read_c3d(kSample).point_count;
  expect_rejected("index", {"--joints-left={0;1;2;999}", kRight},
                  "--joints-left: point index 999 is out of range: " + kSample + " has " + std::to_string(points) +
                      " points (0.." + std::to_string(points - 1) + "; `legik inspect` lists them)");
}

TEST(CliSolveErrors, MalformedJointList) {
  expect_rejected("commas", {"--joints-left={LASI,LKNE,LHEE,LTOE}", kRight},
                  "--joints-left: expected ';' between joints or '}' at character 6, got ','; joints are separated "
                  "by ';', not ',' (e.g. {LASI;LKNE;LANK;LTOE})");
  expect_rejected("braces", {"--joints-left=LASI;LKNE", kRight},
                  "--joints-left: expected '{' to open the joint list at character 1, got 'L' (e.g. "
                  "{LASI;LKNE;LANK;LTOE})");
}

TEST(CliSolveErrors, ChainTooShort) {
  expect_rejected("short", {"--joints-left={LASI}", kRight},
                  "--joints-left: the left chain needs at least 2 joints (root and tip), got 1");
}

TEST(CliSolveErrors, ConstraintOutsideTheChain) {
  expect_rejected("constraint", {kLeft, kRight, "--joints-constraints-left={RKNE->[1,1,1,1]}"},
                  "--joints-constraints-left: constraint for joint RKNE (RKNE), which is not in the left chain "
                  "{LASI;LKNE;LHEE;LTOE}");
  expect_rejected("constraint_syntax", {kLeft, kRight, "--joints-constraints-left={LKNE->[1;1;1;1]}"},
                  "--joints-constraints-left: expected ',' between angles at character 10, got ';'; angles are "
                  "separated by ',', joints by ';' (e.g. {LKNE->[30,30,1,1];LANK->[10,10,10,10]})");
  expect_rejected("constraint_variant", {kLeft, kRight, "-u", "--joints-constraints-left={LKNE->[1,1,1,1]}"},
                  "joint constraints need the constrained variant (-c), not unconstrained");
}

TEST(CliSolveErrors, OneChainOnly) {
  expect_rejected("one_chain", {kLeft}, "both chains are needed: --joints-right is missing");
}

TEST(CliSolveErrors, ExclusiveCalibrationOptions) {
  const auto dir = test::scratch_dir("cli_err_calibration");
  const auto r = test::run_cli({"solve", kSample, (dir / "out.c3d").string(), "--calibration-frames", "10",
                                "--calibration-seconds", "1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--calibration-frames excludes --calibration-seconds"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.c3d"));
}

TEST(CliSolveErrors, BadConfigNamesTheJsonPath) {
  const auto dir = test::scratch_dir("cli_err_config_file");
  const auto config = dir / "bad.json";
  std::ofstream(config) << R"({"chains": {"left": {"joints": ["LASI", "LKNE"], "constrains": {}}}})";
  expect_rejected("config", {"--config", config.string()},
                  "--config " + config.string() +
                      ": /chains/left/constrains: unknown key (expected one of: joints, constraints)");
}

TEST(CliSolveErrors, UnwritableOutputs) {
  const auto dir = test::scratch_dir("cli_err_unwritable");
  auto r = test::run_cli({"solve", kSample, (dir / "missing" / "out.c3d").string(), kLeft, kRight, "--results",
                          (dir / "res").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "legik: cannot write " + (dir / "missing" / "out.c3d").string() + ": No such file or directory\n");
  std::ofstream(dir / "file") << "x";
  r = test::run_cli({"solve", kSample, (dir / "out.c3d").string(), kLeft, kRight, "--results",
                     (dir / "file" / "res").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("legik: --results " + (dir / "file" / "res").string() + ": cannot create the directory: ", 0),
            0u)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.c3d"));
}

TEST(CliSolveErrors, NoChainNoMarkerSetWithoutATerminal) {
  // A trial whose labels match no preset.
  Trial t;
  t.labels = {"A", "B", "C", "D"};
  t.rate = 100;
  t.frame_count = 20;
  t.units = "m";
  for (std::size_t i = 0; i < t.frame_count * 4; ++i) t.markers.push_back({0.1 * static_cast<double>(i % 4), 0, 1});
  const auto dir = test::scratch_dir("cli_err_no_chain");
  write_c3d(c3d_from_trial(t), dir / "odd.c3d");
  const auto r = test::run_cli({"solve", (dir / "odd.c3d").string(), (dir / "out.c3d").string(), "--results",
                                (dir / "res").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("legik: missing --joints-left and --joints-right: no chain given and no known marker set in " +
                            (dir / "odd.c3d").string(),
                        0),
            0u)
      << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1);
  for (const char* s : {"Landmarks found: left: none; right: none", "Closest protocol: '",
                        "Try: --joints-left='{?;?;?;?}' --joints-right='{?;?;?;?}'"}) {
    EXPECT_NE(r.err.find(s), std::string::npos) << s << "\n" << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out.c3d"));
}

TEST(CliSolveErrors, PartialMarkerSetGetsTheClosestProtocolAndAJointsLine) {
  // Plug-in Gait without toes: exit 2, what plug-in-gait lacks, a ready line ("?" for the toes).
  Trial t;
  t.labels = {"LASI", "RASI", "LKNE", "RKNE", "LANK", "RANK", "LHEE", "RHEE"};
  t.rate = 100;
  t.frame_count = 20;
  t.units = "m";
  for (std::size_t i = 0; i < t.frame_count * 8; ++i) t.markers.push_back({0.1 * static_cast<double>(i % 8), 0, 1});
  const auto dir = test::scratch_dir("cli_err_partial_set");
  write_c3d(c3d_from_trial(t), dir / "noheel.c3d");
  const auto r = test::run_cli({"solve", (dir / "noheel.c3d").string(), (dir / "out.c3d").string(), "--results",
                                (dir / "res").string()});
  EXPECT_EQ(r.exit_code, 2);
  for (const char* s : {"Closest protocol: 'plug-in-gait' (6 of 8 chain landmarks), lacks left toe (LTOE), right toe (RTOE)",
                        "--joints-left='{LASI;LKNE;LHEE;?}' --joints-right='{RASI;RKNE;RHEE;?}'"}) {
    EXPECT_NE(r.err.find(s), std::string::npos) << s << "\n" << r.err;
  }
}

TEST(CliSolveErrors, MissingInputFile) {
  const auto dir = test::scratch_dir("cli_err_missing_input");
  const auto r = test::run_cli({"solve", (dir / "nope.c3d").string(), (dir / "out.c3d").string(), kLeft, kRight,
                                "--results", (dir / "res").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("legik: ", 0), 0u);
  EXPECT_NE(r.err.find("nope.c3d"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1);
}

}  // namespace
}  // namespace legik
