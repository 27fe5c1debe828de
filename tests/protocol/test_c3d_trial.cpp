// C3dFile → Trial: metres at the edge, validity rules, units, warnings carried over.
#include <cmath>

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "tests/protocol/c3d_test_util.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

C3dFile one_frame(std::string_view units, std::vector<C3dSample> samples) {
  Trial t;
  t.rate = 50.0;
  t.frame_count = 1;
  t.units = "mm";
  for (std::size_t i = 0; i < samples.size(); ++i) t.labels.push_back("P" + std::to_string(i));
  t.markers.resize(samples.size());
  C3dFile f = c3d_from_trial(t);
  f.points = std::move(samples);
  if (units.empty()) {
    auto& params = f.group("POINT").parameters;
    std::erase_if(params, [](const C3dParameter& p) { return p.name == "UNITS"; });
  } else {
    f.group("POINT").set(C3dParameter::make_string("UNITS", units));
  }
  return f;
}

TEST(C3dTrial, ValidityRules) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const C3dFile f = one_frame("mm", {{1, 2, 3, 0},        // valid
                                     {1, 2, 3, -1},       // negative residual
                                     {0, 0, 0, 0},        // the common "missing" encoding
                                     {0, 0, 0, 2.5F},     // at the origin, but measured
                                     {nan, 2, 3, 0},      // NaN stored
                                     {4, 5, 6, 1.7e38F},  // garbage residual, still >= 0
                                     {0, 0, 0, 65535.0F}, // the int16 -1 stored unsigned
                                     {4, 5, 6, 32768.0F}, // any int16 with the sign bit set
                                     {4, 5, 6, 32767.0F}}); // the largest valid word
  const Trial t = to_trial(f);
  ASSERT_EQ(t.frame_count, 1U);
  const auto m = t.frame(0);
  EXPECT_TRUE(m[0].valid());
  EXPECT_DOUBLE_EQ(m[0].x, 0.001);
  EXPECT_DOUBLE_EQ(m[0].z, 0.003);
  EXPECT_FALSE(m[1].valid());
  EXPECT_FALSE(m[2].valid());
  EXPECT_TRUE(m[3].valid());
  EXPECT_FALSE(m[4].valid());
  EXPECT_TRUE(m[5].valid());
  EXPECT_FALSE(m[6].valid());
  EXPECT_FALSE(m[7].valid());
  EXPECT_TRUE(m[8].valid());
}

TEST(C3dTrial, UnitsAreConvertedAndKept) {
  const Trial metres = to_trial(one_frame("m", {{1, 2, 3, 0}}));
  EXPECT_EQ(metres.units, "m");
  EXPECT_DOUBLE_EQ(metres.metres_per_unit, 1.0);
  EXPECT_DOUBLE_EQ(metres.frame(0)[0].y, 2.0);
  EXPECT_TRUE(metres.warnings.empty());
  const Trial cm = to_trial(one_frame("cm", {{1, 2, 3, 0}}));
  EXPECT_DOUBLE_EQ(cm.frame(0)[0].z, 0.03);
}

TEST(C3dTrial, UnknownOrMissingUnitsAssumeMillimetresWithAWarning) {
  for (const char* units : {"furlong", ""}) {
    SCOPED_TRACE(units);
    const Trial t = to_trial(one_frame(units, {{1000, 0, 0, 0}}));
    EXPECT_EQ(t.units, "mm");
    EXPECT_DOUBLE_EQ(t.metres_per_unit, 1e-3);
    EXPECT_DOUBLE_EQ(t.frame(0)[0].x, 1.0);
    ASSERT_EQ(t.warnings.size(), 1U);
    EXPECT_NE(t.warnings[0].find("assuming mm"), std::string::npos) << t.warnings[0];
  }
}

TEST(C3dTrial, MotiveFileKeepsFirstFrameZeroAndWarnings) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const C3dFile f = read_c3d(data / "c3d" / "ktk" / "walkingOptiTrack.c3d");
  const Trial t = to_trial(f);
  EXPECT_EQ(t.first_frame, 0);
  EXPECT_EQ(t.frame_count, 3361U);
  EXPECT_EQ(t.format, "c3d");
  EXPECT_EQ(t.labels, f.point_labels());
  EXPECT_EQ(t.warnings, f.warnings);
  EXPECT_FALSE(t.warnings.empty());  // POINT:DATA_START 0
}

TEST(C3dTrial, DuplicateLabelsAreKeptAndLookupIsTheFirst) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Trial t = to_trial(read_c3d(data / "c3d" / "ktk" / "duplicate_labels.c3d"));
  ASSERT_EQ(t.point_count(), 48U);
  std::size_t first = 48;
  std::size_t count = 0;
  for (std::size_t i = 0; i < t.labels.size(); ++i) {
    if (t.labels[i] == "CLAVD") {
      first = std::min(first, i);
      ++count;
    }
  }
  EXPECT_GT(count, 1U);
  EXPECT_EQ(t.find("CLAVD"), first);
  bool warned = false;
  for (const auto& w : t.warnings) warned |= w.find("duplicate point labels") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(C3dTrial, LoadTrialReadsC3dByContent) {
  const auto dir = test::scratch_dir("c3d_load_trial");
  const auto path = dir / "named_like.trc";
  const Trial written = test::synthetic_trial(3, 20);
  write_c3d(c3d_from_trial(written), path);
  const Trial t = load_trial(path);
  EXPECT_EQ(t.format, "c3d");
  EXPECT_EQ(t.labels, written.labels);
  EXPECT_EQ(t.frame_count, 20U);
}

TEST(C3dTrial, FromTrialWritesTheTrialsUnits) {
  Trial t = test::synthetic_trial(2, 3);
  t.units = "m";
  const C3dFile f = c3d_from_trial(t);
  EXPECT_EQ(f.point_units(), "m");
  const auto& m = t.markers[0];
  EXPECT_FLOAT_EQ(f.points[0].x, static_cast<float>(m.x));
  EXPECT_EQ(f.find("ANALOG", "USED")->number(), 0.0);
  EXPECT_EQ(f.find("POINT", "USED")->number(), 2.0);
}

}  // namespace
}  // namespace legik
