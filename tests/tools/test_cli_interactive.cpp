// `legik solve` without a chain on a terminal: the thesis's interactive flow (run under script(1),
// which gives legik a pseudo-terminal; the answers come from a pipe).
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

TEST(CliInteractive, AsksForEachLegsJointsOnATerminal) {
  if (!std::filesystem::exists("/usr/bin/script")) GTEST_SKIP() << "/usr/bin/script (util-linux) not found";
  Trial t;  // labels that match no preset, points 10 cm apart, 50 frames
  t.labels = {"A", "B", "C", "D"};
  t.rate = 100;
  t.frame_count = 50;
  t.units = "m";
  for (std::size_t f = 0; f < t.frame_count; ++f) {
    for (std::size_t p = 0; p < 4; ++p) t.markers.push_back({0.1 * static_cast<double>(p), 0.01 * static_cast<double>(p * p), 1.0});
  }
  const auto dir = test::scratch_dir("cli_interactive");
  write_c3d(c3d_from_trial(t), dir / "odd.c3d");
  const std::string solve = "'" + test::cli_path().string() + "' solve '" + (dir / "odd.c3d").string() + "' '" +
                            (dir / "out.c3d").string() + "' --results '" + (dir / "res").string() + "'";
  // A malformed answer is explained and asked again; then both legs are given.
  const std::string cmd = "printf '{0,1,2}\\n{0;1;2}\\n{1;2;3}\\n' | script -qec \"" + solve + "\" /dev/null >'" +
                          (dir / "session.txt").string() + "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << test::read_file(dir / "session.txt");
  const std::string session = test::read_file(dir / "session.txt");
  EXPECT_NE(session.find("no chain given and no known marker set. Points:"), std::string::npos) << session;
  EXPECT_NE(session.find("    3  D"), std::string::npos) << session;
  EXPECT_NE(session.find("left leg joints, root first"), std::string::npos) << session;
  EXPECT_NE(session.find("joints are separated by ';', not ','"), std::string::npos) << session;
  EXPECT_NE(session.find("right leg joints, root first"), std::string::npos) << session;
  const C3dFile out = read_c3d(dir / "out.c3d");
  EXPECT_EQ(out.point_count, 4u + 6u);
}

TEST(CliInteractive, DrawsAFrameProgressBarOnATerminalOnly) {
  if (!std::filesystem::exists("/usr/bin/script")) GTEST_SKIP() << "/usr/bin/script (util-linux) not found";
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = test::scratch_dir("cli_progress");
  const std::string in = (data / "c3d/btk/PiG/PiG_Motion3_FF.c3d").string();
  const std::string solve = "'" + test::cli_path().string() + "' solve '" + in + "' '" +
                            (dir / "out.c3d").string() + "' --results '" + (dir / "res").string() + "'";
  // On a pseudo-terminal: the solving step counts frames up to all 293 of them.
  const std::string tty = "script -qec \"" + solve + "\" /dev/null </dev/null >'" +
                          (dir / "tty.txt").string() + "' 2>&1";
  ASSERT_EQ(std::system(tty.c_str()), 0) << test::read_file(dir / "tty.txt");
  const std::string shown = test::read_file(dir / "tty.txt");
  EXPECT_NE(shown.find("solving 293 frames: 293/293 (100 %)"), std::string::npos) << shown;
  EXPECT_NE(shown.find("\033[K"), std::string::npos) << "the bar redraws its line";
  // Redirected: no bar, no control characters.
  const std::string piped = solve + " 2>'" + (dir / "piped.txt").string() + "' >/dev/null";
  ASSERT_EQ(std::system(piped.c_str()), 0);
  const std::string err = test::read_file(dir / "piped.txt");
  EXPECT_EQ(err.find("\033["), std::string::npos) << err;
  EXPECT_EQ(err.find("293/293"), std::string::npos) << err;
}

}  // namespace
}  // namespace legik
