#include "protocol/trial.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "protocol/file_error.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

std::filesystem::path write_file(const std::filesystem::path& dir, const std::string& name,
                                 const std::string& bytes) {
  const auto path = dir / name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

std::string load_error(const std::filesystem::path& path) {
  try {
    (void)load_trial(path);
  } catch (const FileError& e) {
    return e.what();
  }
  return "";
}

const char* const kTinyTrc =
    "PathFileType\t4\t(X/Y/Z)\tt.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
    "50\t50\t1\t1\tm\n"
    "Frame#\tTime\tLTOE\n"
    "\t\tX1\tY1\tZ1\n"
    "7\t0\t0.5\t0.25\t0.125\n";

TEST(LoadTrial, ChoosesTrcByContentNotExtension) {
  const auto dir = test::scratch_dir("load_trial_trc");
  const Trial t = load_trial(write_file(dir, "really_a_trc.c3d", kTinyTrc));
  EXPECT_EQ(t.format, "trc");
  EXPECT_EQ(t.first_frame, 7);
  EXPECT_DOUBLE_EQ(t.frame(0)[0].z, 0.125);
}

TEST(LoadTrial, ReadsASharedTrcFile) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial t = load_trial(data / "trc/osim/subject01_walk1.trc");
  EXPECT_EQ(t.format, "trc");
  EXPECT_EQ(t.frame_count, 151U);
  EXPECT_EQ(t.labels.size(), 41U);
}

TEST(LoadTrial, RejectsWhatIsNeither) {
  const auto dir = test::scratch_dir("load_trial_bad");
  const auto text = write_file(dir, "notes.txt", "xP: a text file whose byte 1 is 'P'\n");
  EXPECT_NE(load_error(text).find("notes.txt: at byte 1: neither a C3D file (byte 1 is 0x50"),
            std::string::npos)
      << load_error(text);
  const auto elf = write_file(dir, "program", std::string("\x7f" "ELF\x02\x01\x01\0", 8));
  EXPECT_NE(load_error(elf).find("byte 1 is 0x45"), std::string::npos);
  EXPECT_NE(load_error(write_file(dir, "empty.trc", "")).find("empty file"), std::string::npos);
  EXPECT_NE(load_error(dir / "missing.c3d").find("missing.c3d: cannot open"), std::string::npos);
}

}  // namespace
}  // namespace legik
