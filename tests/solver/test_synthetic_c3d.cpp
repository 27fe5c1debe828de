// The synthetic trial through the C3D writer and reader, and through `legik synth`.
#include "solver/synthetic_trial.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>

#include <sys/wait.h>

#include "protocol/c3d_file.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct CliRun {
  int exit_code;
  std::string err;
};

//! Runs `legik synth <args>` with stderr captured.
CliRun synth(const std::filesystem::path& dir, const std::string& args) {
  const auto err = dir / "stderr.txt";
  const std::string cmd = "'" + test::cli_path().string() + "' synth " + args + " >/dev/null 2>'" +
                          err.string() + "'";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(err)};
}

TEST(SyntheticC3d, RoundTripKeepsLabelsAndPositions) {
  SynthOptions o;
  o.marker_set = MarkerSet::OptitrackBaseline;
  o.motion = Motion::Jog;
  o.seconds = 4.0;
  o.rate = 120.0;
  o.noise_mm = 1.0;
  const Trial trial = make_synthetic_trial(o);
  const auto bytes = encode_c3d(c3d_from_trial(trial));
  const Trial back = to_trial(parse_c3d(bytes, "synthetic.c3d"));
  EXPECT_EQ(back.labels, trial.labels);
  EXPECT_EQ(back.frame_count, trial.frame_count);
  EXPECT_DOUBLE_EQ(back.rate, 120.0);
  ASSERT_EQ(back.markers.size(), trial.markers.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < trial.markers.size(); ++i) {
    ASSERT_TRUE(back.markers[i].valid()) << i;
    worst = std::max(worst, (to_vec(back.markers[i]) - to_vec(trial.markers[i])).norm());
  }
  EXPECT_LT(worst, 1e-5);  // float storage of metres over ~10 m of travel
}

TEST(SyntheticC3d, CliWritesByteIdenticalFilesForASeed) {
  const auto dir = test::scratch_dir("synth_cli_seed");
  const std::string common = " --seconds 3 --rate 100 --noise-mm 1 --markerset rizzoli";
  ASSERT_EQ(synth(dir, "'" + (dir / "a.c3d").string() + "'" + common + " --seed 7").exit_code, 0);
  ASSERT_EQ(synth(dir, "'" + (dir / "b.c3d").string() + "'" + common + " --seed 7").exit_code, 0);
  ASSERT_EQ(synth(dir, "'" + (dir / "c.c3d").string() + "'" + common + " --seed 8").exit_code, 0);
  const std::string a = slurp(dir / "a.c3d");
  EXPECT_GT(a.size(), 512U);
  EXPECT_EQ(a, slurp(dir / "b.c3d"));
  EXPECT_NE(a, slurp(dir / "c.c3d"));
  const Trial t = load_trial(dir / "a.c3d");
  EXPECT_EQ(t.format, "c3d");
  EXPECT_EQ(t.frame_count, 300U);
  EXPECT_EQ(t.labels.size(), marker_definitions(MarkerSet::Rizzoli).size() + 8);
  EXPECT_TRUE(t.find("RKJC").has_value());
}

TEST(SyntheticC3d, CliRejectsBadOptionsNamingThem) {
  const auto dir = test::scratch_dir("synth_cli_bad");
  const std::string out = "'" + (dir / "x.c3d").string() + "'";
  const std::pair<std::string, std::string> cases[] = {
      {"--markerset vicon", "--markerset: unknown marker set 'vicon'"},
      {"--motion run", "--motion: unknown motion 'run'"},
      {"--seconds 0", "--seconds must be in (0, 3600]"},
      {"--rate 20000", "--rate must be in [1, 10000]"},
      {"--noise-mm -2", "--noise-mm must be in [0, 100]"},
      {"--height 0.5", "--height must be in [1, 2.5]"},
      {"--seed -1", "--seed must be a whole number"},
      {"--seconds 3600 --rate 9000", "--seconds * --rate gives"},
      {"--rate abc", "--rate"},
  };
  for (const auto& [args, message] : cases) {
    const CliRun r = synth(dir, out + " " + args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << " → " << r.err;
  }
  const CliRun trc = synth(dir, "'" + (dir / "x.trc").string() + "'");
  EXPECT_EQ(trc.exit_code, 2);
  EXPECT_NE(trc.err.find("OUT must name a .c3d file"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.c3d"));
}

}  // namespace
}  // namespace legik
