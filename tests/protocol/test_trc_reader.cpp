#include "protocol/trc_reader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "protocol/file_error.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

//! A small well-formed TRC (tabs, mm, 2 markers, 3 frames) that the quirk tests mutate.
std::string small_trc() {
  return "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n"
         "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
         "OrigNumFrames\n"
         "120.00\t120.00\t3\t2\tmm\t120.00\t1\t3\n"
         "Frame#\tTime\tLASI\t\t\tRASI\t\t\n"
         "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
         "\n"
         "1\t0.000\t1.0\t2.0\t3.0\t4.0\t5.0\t6.0\n"
         "2\t0.008\t1.5\t2.5\t3.5\t4.5\t5.5\t6.5\n"
         "3\t0.017\t-1e3\t+2\t0\t4\t5\t6\n";
}

std::string replace_line(const std::string& text, int line_no, const std::string& with) {
  std::istringstream in(text);
  std::string out;
  std::string line;
  for (int i = 1; std::getline(in, line); ++i) out += (i == line_no ? with : line) + "\n";
  return out;
}

bool has_warning(const Trial& t, const std::string& part) {
  return std::any_of(t.warnings.begin(), t.warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

//! The FileError message for parsing `text`, or "" when it parses.
std::string parse_error(const std::string& text) {
  try {
    (void)parse_trc(text, "bad.trc");
  } catch (const FileError& e) {
    return e.what();
  }
  return "";
}

TEST(TrcReader, ReadsTheSmallFile) {
  const Trial t = parse_trc(small_trc(), "small.trc");
  EXPECT_EQ(t.format, "trc");
  EXPECT_EQ(t.source, "small.trc");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"LASI", "RASI"}));
  EXPECT_EQ(t.frame_count, 3U);
  EXPECT_DOUBLE_EQ(t.rate, 120.0);
  EXPECT_EQ(t.units, "mm");
  EXPECT_DOUBLE_EQ(t.metres_per_unit, 1e-3);
  EXPECT_EQ(t.first_frame, 1);
  EXPECT_DOUBLE_EQ(t.frame(0)[0].x, 0.001);
  EXPECT_DOUBLE_EQ(t.frame(1)[1].z, 0.0065);
  EXPECT_DOUBLE_EQ(t.frame(2)[0].x, -1.0);
  EXPECT_DOUBLE_EQ(t.frame(2)[0].y, 0.002);
  EXPECT_TRUE(t.warnings.empty());
}

TEST(TrcReader, RunsOfTabsAndSpacesInTheHeaderValues) {
  // As in OpenSim's motion_capture_walk.trc: a single-tab split would shift every field.
  const auto text = replace_line(small_trc(), 3, "  120.0\t\t  120.0\t\t    3\t\t     2\t\t cm\t  120.0\t  1\t 3");
  const Trial t = parse_trc(text, "x.trc");
  EXPECT_DOUBLE_EQ(t.rate, 120.0);
  EXPECT_EQ(t.units, "cm");
  EXPECT_DOUBLE_EQ(t.frame(0)[0].x, 0.01);
  EXPECT_TRUE(t.warnings.empty());
}

TEST(TrcReader, TrailingTabsAndCrLfAreHarmless) {
  std::string text;
  for (char c : small_trc()) {
    if (c == '\n') text += "\t\r\n";
    else text += c;
  }
  const Trial t = parse_trc(text, "x.trc");
  EXPECT_EQ(t.labels.size(), 2U);
  EXPECT_EQ(t.frame_count, 3U);
  EXPECT_DOUBLE_EQ(t.frame(2)[1].z, 0.006);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

TEST(TrcReader, NumMarkersDisagreeingWithLabelsTrustsLabels) {
  const auto text = replace_line(small_trc(), 3, "120.00\t120.00\t3\t66\tmm\t120.00\t1\t3");
  const Trial t = parse_trc(text, "x.trc");
  EXPECT_EQ(t.labels.size(), 2U);
  EXPECT_TRUE(has_warning(t, "NumMarkers says 66"));
}

TEST(TrcReader, RaggedRowsAndEmptyCellsAreMissingMarkers) {
  auto text = replace_line(small_trc(), 7, "1\t0.000\t\t\t\t4.0\t5.0\t6.0");
  text = replace_line(text, 8, "2\t0.008\t1.5\t2.5\t3.5");  // row ends after the first marker
  text = replace_line(text, 9, "3\t0.017\t1\t\t3\t4\t5\t6\t7\t8\t9");  // partial + extra columns
  const Trial t = parse_trc(text, "x.trc");
  ASSERT_EQ(t.frame_count, 3U);
  EXPECT_FALSE(t.frame(0)[0].valid());
  EXPECT_TRUE(t.frame(0)[1].valid());
  EXPECT_TRUE(t.frame(1)[0].valid());
  EXPECT_FALSE(t.frame(1)[1].valid());
  EXPECT_FALSE(t.frame(2)[0].valid());
  EXPECT_DOUBLE_EQ(t.frame(2)[1].x, 0.004);
  EXPECT_TRUE(has_warning(t, "beyond the 2 labelled markers"));
  EXPECT_TRUE(has_warning(t, "only some of X/Y/Z"));
}

TEST(TrcReader, FirstFrameComesFromTheFrameColumn) {
  auto text = replace_line(small_trc(), 7, "100\t0.000\t1\t2\t3\t4\t5\t6");
  text = replace_line(text, 8, "101\t0.008\t1\t2\t3\t4\t5\t6");
  text = replace_line(text, 9, "105\t0.017\t1\t2\t3\t4\t5\t6");
  const Trial t = parse_trc(text, "x.trc");
  EXPECT_EQ(t.first_frame, 100);
  EXPECT_TRUE(has_warning(t, "not consecutive"));
}

TEST(TrcReader, FirstFrameFallsBackToOrigDataStartFrame) {
  auto text = replace_line(small_trc(), 3, "120.00\t120.00\t3\t2\tmm\t120.00\t42\t3");
  text = replace_line(text, 7, "\t0.000\t1\t2\t3\t4\t5\t6");
  text = replace_line(text, 8, "\t0.008\t1\t2\t3\t4\t5\t6");
  text = replace_line(text, 9, "\t0.017\t1\t2\t3\t4\t5\t6");
  EXPECT_EQ(parse_trc(text, "x.trc").first_frame, 42);
}

TEST(TrcReader, SpaceSeparatedRowsAndLoneCrLineEnds) {
  std::string text = small_trc();
  text = replace_line(text, 7, "1 0.000   1.0 2.0 3.0   4.0 5.0 6.0");
  std::replace(text.begin(), text.end(), '\n', '\r');
  const Trial t = parse_trc(text, "x.trc");
  EXPECT_EQ(t.frame_count, 3U);
  EXPECT_DOUBLE_EQ(t.frame(0)[1].x, 0.004);
}

TEST(TrcReader, CameraRateStandsInForABadDataRate) {
  const auto text = replace_line(small_trc(), 3, "0\t60\t3\t2\tmm\t120.00\t1\t3");
  const Trial t = parse_trc(text, "x.trc");
  EXPECT_DOUBLE_EQ(t.rate, 60.0);
  EXPECT_TRUE(has_warning(t, "CameraRate"));
}

TEST(TrcReader, NumFramesDisagreeingWithRowsWarns) {
  const auto text = replace_line(small_trc(), 3, "120.00\t120.00\t10\t2\tmm\t120.00\t1\t10");
  const Trial t = parse_trc(text, "x.trc");
  EXPECT_EQ(t.frame_count, 3U);
  EXPECT_TRUE(has_warning(t, "NumFrames says 10"));
}

TEST(TrcReaderBadInput, NotATrc) {
  EXPECT_NE(parse_error("").find("bad.trc: line 1: not a TRC"), std::string::npos);
  EXPECT_NE(parse_error("hello\nworld\n").find("line 1: not a TRC"), std::string::npos);
  EXPECT_NE(parse_error(std::string("PathFileType\0\x50", 14)).find("binary"), std::string::npos);
}

TEST(TrcReaderBadInput, TruncatedHeaderNamesTheMissingLine) {
  EXPECT_NE(parse_error("PathFileType\t4\n").find("line 2: file ends"), std::string::npos);
  const std::string head = small_trc().substr(0, small_trc().find("Frame#"));
  EXPECT_NE(parse_error(head).find("line 4: file ends"), std::string::npos);
  const std::string no_rows = small_trc().substr(0, small_trc().find("\n1\t"));
  EXPECT_NE(parse_error(no_rows).find("no data rows"), std::string::npos);
}

TEST(TrcReaderBadInput, AbsurdCountsAndRates) {
  EXPECT_NE(parse_error(replace_line(small_trc(), 3, "120\t120\t3\t-5\tmm\t120\t1\t3"))
                .find("line 3: NumMarkers '-5'"),
            std::string::npos);
  EXPECT_NE(parse_error(replace_line(small_trc(), 3, "120\t120\t1e12\t2\tmm\t120\t1\t3"))
                .find("line 3: NumFrames '1e12'"),
            std::string::npos);
  EXPECT_NE(parse_error(replace_line(small_trc(), 3, "abc\tnan\t3\t2\tmm\t120\t1\t3"))
                .find("line 3: DataRate 'abc'"),
            std::string::npos);
  EXPECT_NE(parse_error(replace_line(small_trc(), 3, "120\t120\t3\t2\tfurlong\t120\t1\t3"))
                .find("line 3: unknown Units 'furlong'"),
            std::string::npos);
}

TEST(TrcReaderBadInput, LabelRow) {
  EXPECT_NE(parse_error(replace_line(small_trc(), 4, "Frame#\tTime\t\t\t")).find("line 4: no marker"),
            std::string::npos);
  EXPECT_NE(parse_error(replace_line(small_trc(), 4, "X\tY\tA")).find("line 4: expected"),
            std::string::npos);
}

TEST(TrcReaderBadInput, NonNumericCellsNameLineAndColumn) {
  const auto msg = parse_error(replace_line(small_trc(), 8, "2\t0.008\t1.5\t2.5x\t3.5\t4\t5\t6"));
  EXPECT_NE(msg.find("line 8: column 4 ('LASI'): '2.5x' is not a number"), std::string::npos)
      << msg;
  EXPECT_NE(parse_error(replace_line(small_trc(), 9, "three\t0\t1\t2\t3\t4\t5\t6"))
                .find("line 9: Frame# 'three'"),
            std::string::npos);
}

TEST(TrcReaderBadInput, MissingFileNamesIt) {
  try {
    (void)read_trc("/nonexistent/dir/walk.trc");
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/dir/walk.trc");
  }
}

TEST(TrcReaderBadInput, MutatedFilesThrowFileErrorOrParse) {
  // Seeded byte mutations and truncations: every outcome is a Trial or a FileError, never a crash.
  const std::string base = small_trc();
  std::mt19937_64 rng(7);
  const std::string alphabet = "\t\n\r 0123456789.-+eXnaF#\x01";
  for (int i = 0; i < 3000; ++i) {
    std::string text = base.substr(0, rng() % (base.size() + 1));
    const int edits = static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      text[rng() % text.size()] = alphabet[rng() % alphabet.size()];
    }
    try {
      const Trial t = parse_trc(text, "m.trc");
      EXPECT_EQ(t.markers.size(), t.frame_count * t.labels.size());
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find("m.trc: "), std::string::npos);
    }
  }
}

// ---- the shared real files, against reference.jsonl and values read from the raw text ----------

nlohmann::json reference_for(const std::filesystem::path& dir, const std::string& file) {
  std::ifstream in(dir / "reference.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    if (j.at("file") == file) return j;
  }
  return {};
}

struct RealFile {
  std::string file;
  double rate;
  std::size_t warnings;
};

class TrcRealFiles : public ::testing::TestWithParam<RealFile> {};

TEST_P(TrcRealFiles, MatchesReference) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto& p = GetParam();
  const auto dir = data / "trc";
  const auto ref = reference_for(dir, p.file);
  ASSERT_FALSE(ref.is_null()) << p.file;
  const Trial t = read_trc(dir / p.file);
  EXPECT_EQ(t.labels, ref.at("labels").get<std::vector<std::string>>());
  EXPECT_EQ(t.frame_count, ref.at("rows").get<std::size_t>());
  EXPECT_EQ(t.markers.size(), t.frame_count * t.labels.size());
  // reference.jsonl's "meta" split line 3 on single tabs, which is wrong for
  // motion_capture_walk.trc (runs of tabs), so the rate is pinned per file from the raw text.
  EXPECT_DOUBLE_EQ(t.rate, p.rate);
  EXPECT_EQ(t.units, "mm");
  EXPECT_EQ(t.first_frame, std::stoll(ref.at("first").at(0).get<std::string>()));
  EXPECT_EQ(t.warnings.size(), p.warnings);
}

INSTANTIATE_TEST_SUITE_P(Shared, TrcRealFiles,
                         ::testing::Values(RealFile{"btk/Gait.trc", 100.0, 2},
                                           RealFile{"osim/motion_capture_walk.trc", 100.0, 0},
                                           RealFile{"osim/subject01_static.trc", 60.0, 0},
                                           RealFile{"osim/subject01_walk1.trc", 60.0, 0}));

//! Expects marker `label` at 0-based frame k to be (x, y, z) mm as written in the file.
void expect_marker(const Trial& t, std::size_t k, const std::string& label, double x, double y,
                   double z) {
  const auto i = t.find(label);
  ASSERT_TRUE(i.has_value()) << label;
  const Marker m = t.frame(k)[*i];
  EXPECT_NEAR(m.x, x * 1e-3, 1e-12) << label << " frame " << k;
  EXPECT_NEAR(m.y, y * 1e-3, 1e-12) << label << " frame " << k;
  EXPECT_NEAR(m.z, z * 1e-3, 1e-12) << label << " frame " << k;
}

TEST(TrcRealValues, ValuesAtRowsMatchTheRawText) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "trc";
  const Trial gait = read_trc(dir / "btk/Gait.trc");
  expect_marker(gait, 293, "R.ASIS", -164.98228, 90.85989, 919.21301);
  expect_marker(gait, 200, "L.Heel", 1572.33142, -79.14378, 52.56164);
  EXPECT_FALSE(gait.frame(0)[*gait.find("R.ASIS")].valid());
  const Trial walk = read_trc(dir / "osim/motion_capture_walk.trc");
  expect_marker(walk, 99, "L.Wrist", 618.332, 917.051, -559.913);
  expect_marker(walk, 237, "R.Toe", 2519.988, 45.040, -145.155);
  const Trial stat = read_trc(dir / "osim/subject01_static.trc");
  expect_marker(stat, 73, "R.Ankle.Med", 443.895600, 103.653230, 165.112230);
  expect_marker(stat, 299, "Top.Head", 573.066280, 1818.215820, 38.064450);
  const Trial walk1 = read_trc(dir / "osim/subject01_walk1.trc");
  expect_marker(walk1, 0, "R.ASIS", 617.247620, 1055.275020, 170.781980);
  expect_marker(walk1, 150, "L.Toe.Med", 1005.319890, 100.283260, -15.739890);
}

TEST(TrcRealValues, GaitKeepsItsGapsAndWarnsAboutUnlabelledColumns) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial gait = read_trc(data / "trc/btk/Gait.trc");
  // Counted from the raw text: 8765 complete X/Y/Z triples in the 33 labelled markers, and 218
  // rows with values past them (NumMarkers says 66).
  const auto valid = std::count_if(gait.markers.begin(), gait.markers.end(),
                                   [](const Marker& m) { return m.valid(); });
  EXPECT_EQ(valid, 8765);
  EXPECT_TRUE(has_warning(gait, "NumMarkers says 66 but line 4 has 33 labels"));
  EXPECT_TRUE(has_warning(gait, "218 rows have values beyond the 33 labelled markers"));
}

}  // namespace
}  // namespace legik
