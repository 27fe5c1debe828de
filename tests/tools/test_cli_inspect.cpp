// `legik inspect` as a user runs it: the binary, its exit code, its JSON keys and values.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "protocol/c3d_file.hpp"
#include "tests/protocol/c3d_test_util.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

CliRun run_inspect(const std::string& args) {
  const auto dir = test::scratch_dir("cli_inspect_run");
  const auto out = dir / "out.txt";
  const auto err = dir / "err.txt";
  const std::string cmd = quoted(test::cli_path().string()) + " inspect " + args + " >" +
                          quoted(out.string()) + " 2>" + quoted(err.string());
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

const std::vector<std::string> kKeys = {"processor", "storage", "points", "frames", "first_frame",
                                        "rate", "units", "labels", "warnings"};

std::vector<std::string> keys_of(const nlohmann::ordered_json& j) {
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  return keys;
}

TEST(CliInspect, JsonHasExactlyTheDocumentedKeys) {
  const auto dir = test::scratch_dir("cli_inspect_json");
  const auto path = dir / "synthetic trial.c3d";
  write_c3d(c3d_from_trial(test::synthetic_trial(3, 25)), path);
  const CliRun r = run_inspect(quoted(path.string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::ordered_json::parse(r.out);
  EXPECT_EQ(keys_of(j), kKeys);
  EXPECT_EQ(j["processor"], "intel");
  EXPECT_EQ(j["storage"], "float");
  EXPECT_EQ(j["points"], 3);
  EXPECT_EQ(j["frames"], 25);
  EXPECT_EQ(j["first_frame"], 1);
  EXPECT_EQ(j["rate"], 100.0);
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["labels"], (std::vector<std::string>{"M0", "M1", "M2"}));
  EXPECT_TRUE(j["warnings"].empty());
}

TEST(CliInspect, FrameMatchesTheReferenceDecoder) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  std::ifstream in(data / "c3d" / "reference.jsonl");
  std::string line;
  std::size_t checked = 0;
  while (std::getline(in, line)) {
    const auto row = nlohmann::json::parse(line);
    const auto file = row["file"].get<std::string>();
    if (file != "c3dorg/sample01/Eb015si.c3d" && file != "ktk/walkingOptiTrack.c3d" &&
        file != "c3dorg/sample00/pyCGM2 lower limb CGM24 Walking01.c3d") {
      continue;
    }
    SCOPED_TRACE(file);
    const auto k = row["mid_frame"].get<std::size_t>();
    const CliRun r = run_inspect(quoted((data / "c3d" / file).string()) + " --json --frame " +
                              std::to_string(k));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::ordered_json::parse(r.out);
    auto keys = kKeys;
    keys.push_back("frame");
    EXPECT_EQ(keys_of(j), keys);
    EXPECT_EQ(j["labels"], row["labels"]);
    const auto& ref = row["mid"];
    ASSERT_EQ(j["frame"].size(), ref.size());
    for (std::size_t p = 0; p < ref.size(); ++p) {
      for (std::size_t c = 0; c < 4; ++c) {
        if (ref[p][c].is_null()) {
          EXPECT_TRUE(j["frame"][p][c].is_null());
        } else {
          EXPECT_NEAR(j["frame"][p][c].get<double>(), ref[p][c].get<double>(),
                      1e-3 + 1e-6 * std::fabs(ref[p][c].get<double>()));
        }
      }
    }
    ++checked;
  }
  EXPECT_EQ(checked, 3U);
}

TEST(CliInspect, TrcFileIsText) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const CliRun r = run_inspect(quoted((data / "trc" / "btk" / "Gait.trc").string()) +
                            " --json --frame 100");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::ordered_json::parse(r.out);
  EXPECT_EQ(j["processor"], "text");
  EXPECT_EQ(j["storage"], "text");
  EXPECT_EQ(j["points"], 33);
  EXPECT_EQ(j["labels"].size(), 33U);
  EXPECT_EQ(j["frame"].size(), 33U);
  EXPECT_FALSE(j["warnings"].empty());  // NumMarkers 66 vs 33 labels
}

TEST(CliInspect, TextSummaryPrintsTheMarkerProtocolMatch) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const CliRun bts = run_inspect(quoted((data / "c3d" / "ezc3d" / "BTS.c3d").string()));
  ASSERT_EQ(bts.exit_code, 0) << bts.err;
  for (const char* s : {"marker protocol: bts-davis [bts-davis.json]", "knee_lateral", "l knee 1", "r knee 1",
                        "thesis chain: complete", "tracked:      missing left ankle_lateral (l mall|l ankle)"}) {
    EXPECT_NE(bts.out.find(s), std::string::npos) << s << "\n" << bts.out;
  }
  // Plug-in Gait without heels: what the thesis chain lacks, and the heel-less chain auto runs.
  const CliRun pig = run_inspect(quoted((data / "c3d" / "c3dorg" / "sample23" / "Vicon_analysis.c3d").string()));
  ASSERT_EQ(pig.exit_code, 0) << pig.err;
  for (const char* s : {"marker protocol: plug-in-gait [plug-in-gait.json]",
                        "thesis chain: missing left heel (LHEE), right heel (RHEE)",
                        "no-heel chain (hip -> knee -> ankle -> toe, hip regressed from the ASIS): complete",
                        "auto choice: model thesis / prior", "marker set 'plug-in-gait-no-heel' detected"}) {
    EXPECT_NE(pig.out.find(s), std::string::npos) << s << "\n" << pig.out;
  }
  // CAST clusters: no chain, the segment-cluster model instead.
  const CliRun cast = run_inspect(quoted((data / "c3d" / "c3dorg" / "sample26" / "Walking_Hybrid_1_1.c3d").string()));
  ASSERT_EQ(cast.exit_code, 0) << cast.err;
  for (const char* s : {"marker protocol: cast [cast.json]", "thesis chain: missing no thesis chain",
                        "cluster (pelvis, thigh, shank and foot clusters of 3+, functional joint centres): complete",
                        "auto choice: model cluster", "marker set 'cast' detected: pelvis, thigh (L_THIGH_1...)",
                        "calibration: left hip: regression (Bell et al. 1990)"}) {
    EXPECT_NE(cast.out.find(s), std::string::npos) << s << "\n" << cast.out;
  }
}

TEST(CliInspect, TextSummaryListsLabelsWithIndices) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const CliRun r = run_inspect(quoted((data / "c3d" / "ktk" / "walkingOptiTrack.c3d").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"processor:   dec", "storage:     int", "points:      12",
                        "frames:      3361", "first_frame: 0", "units:", "labels:", "  0\t",
                        "  11\t", "warnings:", "POINT:DATA_START"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  }
}

TEST(CliInspect, UnreadableInputIsOneLineAndExitCode2) {
  const auto dir = test::scratch_dir("cli_inspect_bad");
  const auto garbage = dir / "garbage.c3d";
  std::ofstream(garbage) << std::string(600, 'x');
  const auto truncated = dir / "short.c3d";
  std::ofstream(truncated, std::ios::binary) << std::string("\x02P", 2) << std::string(100, '\0');
  for (const auto& path : {garbage, truncated, dir / "missing.c3d"}) {
    SCOPED_TRACE(path.string());
    const CliRun r = run_inspect(quoted(path.string()) + " --json");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(r.out.empty());
    EXPECT_NE(r.err.find(path.string()), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  const CliRun s = run_inspect(quoted(truncated.string()));
  EXPECT_NE(s.err.find("at byte"), std::string::npos) << s.err;
}

TEST(CliInspect, FrameOutOfRangeIsExitCode2) {
  const auto dir = test::scratch_dir("cli_inspect_range");
  const auto path = dir / "t.c3d";
  write_c3d(c3d_from_trial(test::synthetic_trial(2, 10)), path);
  for (const char* k : {"10", "-1"}) {
    const CliRun r = run_inspect(quoted(path.string()) + " --frame " + k);
    EXPECT_EQ(r.exit_code, 2) << k;
    EXPECT_NE(r.err.find("--frame"), std::string::npos) << r.err;
  }
  const CliRun last = run_inspect(quoted(path.string()) + " --json --frame 9");
  EXPECT_EQ(last.exit_code, 0) << last.err;
}

}  // namespace
}  // namespace legik
