// Each quirk of shared/docs/c3d-notes.md on a synthetic file built byte by byte, in every
// processor format where it matters.
#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "tests/protocol/c3d_builder.hpp"

namespace legik {
namespace {

using test::C3dBuilder;

constexpr int kPoint = 1;

//! Two points, two frames; point 1 is invalid in frame 1.
const std::vector<float> kValues = {10.5F, -20.0F, 30.25F, 0.0F, 1.0F, 2.0F, 3.0F, 0.0F,
                                    11.5F, -21.0F, 31.25F, 0.0F, 4.0F, 5.0F, 6.0F, -1.0F};

C3dBuilder standard(C3dProcessor proc) {
  C3dBuilder b(proc);
  b.group(kPoint, "POINT");
  b.int_param(kPoint, "USED", 2);
  b.labels_param(kPoint, "LABELS", {"LKNE", "RKNE"});
  return b;
}

void expect_standard_points(const C3dFile& f) {
  ASSERT_EQ(f.point_count, 2U);
  ASSERT_EQ(f.frame_count, 2U);
  EXPECT_EQ(f.point_labels(), (std::vector<std::string>{"LKNE", "RKNE"}));
  EXPECT_FLOAT_EQ(f.sample(0, 0).x, 10.5F);
  EXPECT_FLOAT_EQ(f.sample(0, 0).y, -20.0F);
  EXPECT_FLOAT_EQ(f.sample(0, 0).z, 30.25F);
  EXPECT_FLOAT_EQ(f.sample(1, 0).z, 31.25F);
  EXPECT_FLOAT_EQ(f.sample(1, 1).x, 4.0F);
  EXPECT_TRUE(f.sample(1, 0).valid());
  EXPECT_FALSE(f.sample(1, 1).valid());
}

class EveryEncoding : public ::testing::TestWithParam<std::tuple<C3dProcessor, bool>> {};

TEST_P(EveryEncoding, DecodesTheSamePoints) {
  const auto [proc, is_float] = GetParam();
  C3dBuilder::Header h;
  h.points = 2;
  h.last_frame = 2;
  h.scale = is_float ? -0.25F : 0.25F;
  const C3dFile f = parse_c3d(standard(proc).build(h, kValues), "enc.c3d");
  EXPECT_EQ(f.processor, proc);
  EXPECT_EQ(f.storage, is_float ? C3dStorage::Float : C3dStorage::Int);
  EXPECT_FLOAT_EQ(static_cast<float>(f.rate), 100.0F);
  EXPECT_FLOAT_EQ(f.scale, h.scale);
  EXPECT_EQ(*f.find("POINT", "USED")->number(), 2.0);
  expect_standard_points(f);
  EXPECT_TRUE(f.warnings.empty()) << f.warnings.front();
}

INSTANTIATE_TEST_SUITE_P(C3dQuirks, EveryEncoding,
                         ::testing::Combine(::testing::Values(C3dProcessor::Intel, C3dProcessor::Dec,
                                                              C3dProcessor::Mips),
                                            ::testing::Bool()));

bool has_warning(const C3dFile& f, std::string_view text) {
  for (const auto& w : f.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(C3dQuirks, MissingDescriptionLengthByteIsWalkedByNextOffset) {
  C3dBuilder b(C3dProcessor::Intel);
  b.group(kPoint, "POINT");
  std::vector<std::byte> used;
  b.u16(used, 2);
  b.param(kPoint, "USED", C3dType::Int16, {}, used, /*with_description=*/false);
  b.labels_param(kPoint, "LABELS", {"LKNE", "RKNE"});
  C3dBuilder::Header h;
  h.points = 2;
  h.last_frame = 2;
  const C3dFile f = parse_c3d(b.build(h, kValues), "nodesc.c3d");
  expect_standard_points(f);
  EXPECT_EQ(f.find("POINT", "USED")->description, "");
}

TEST(C3dQuirks, LastNextOffsetPastTheSectionStopsWithAWarning) {
  C3dBuilder b(C3dProcessor::Mips);
  b.group(kPoint, "POINT");
  b.int_param(kPoint, "USED", 2);
  std::vector<std::byte> labels;
  for (char c : std::string("LKNERKNE")) labels.push_back(static_cast<std::byte>(c));
  b.param(kPoint, "LABELS", C3dType::Char, {4, 2}, labels, true, 30000);
  C3dBuilder::Header h;
  h.points = 2;
  h.last_frame = 2;
  h.scale = -1.0F;
  const C3dFile f = parse_c3d(b.build(h, kValues), "overflow.c3d");
  expect_standard_points(f);
  EXPECT_TRUE(has_warning(f, "points past declared parameter section")) << f.warnings.size();
}

TEST(C3dQuirks, DuplicateParameterNamesAreKeptAndLookupIsTheFirst) {
  C3dBuilder b = standard(C3dProcessor::Intel);
  b.group(2, "PROCESSING");
  b.int_param(2, "BODYMASS", 70);
  b.int_param(2, "BODYMASS", 80);
  C3dBuilder::Header h;
  h.points = 2;
  h.last_frame = 2;
  const C3dFile f = parse_c3d(b.build(h, kValues), "dup.c3d");
  ASSERT_NE(f.find_group("PROCESSING"), nullptr);
  EXPECT_EQ(f.find_group("PROCESSING")->parameters.size(), 2U);
  EXPECT_EQ(*f.find("PROCESSING", "BODYMASS")->number(), 70.0);
  EXPECT_TRUE(has_warning(f, "duplicate parameter BODYMASS"));
  // The writer keeps both.
  const C3dFile g = parse_c3d(encode_c3d(f), "dup2.c3d");
  EXPECT_EQ(g.find_group("PROCESSING")->parameters.size(), 2U);
}

TEST(C3dQuirks, MotiveFirstFrameZeroAndDataStartZero) {
  C3dBuilder b = standard(C3dProcessor::Dec);
  b.int_param(kPoint, "DATA_START", 0);
  C3dBuilder::Header h;
  h.points = 2;
  h.first_frame = 0;
  h.last_frame = 1;
  h.scale = 0.25F;
  const C3dFile f = parse_c3d(b.build(h, kValues), "motive.c3d");
  EXPECT_EQ(f.first_frame, 0);
  expect_standard_points(f);
  EXPECT_TRUE(has_warning(f, "POINT:DATA_START=0"));
}

TEST(C3dQuirks, HeaderPointCountWinsOverPointUsed) {
  C3dBuilder b(C3dProcessor::Intel);
  b.group(kPoint, "POINT");
  b.int_param(kPoint, "USED", 3);
  b.labels_param(kPoint, "LABELS", {"LKNE", "RKNE", "XTRA"});
  C3dBuilder::Header h;
  h.points = 2;
  h.last_frame = 2;
  const C3dFile f = parse_c3d(b.build(h, kValues), "used.c3d");
  expect_standard_points(f);
  EXPECT_TRUE(has_warning(f, "POINT:USED=3 != header points 2"));
}

TEST(C3dQuirks, DataShorterThanTheHeaderReadsWholeFrames) {
  C3dBuilder::Header h;
  h.points = 2;
  h.last_frame = 5;  // five frames claimed, two present (plus a partial third)
  std::vector<float> values = kValues;
  values.insert(values.end(), {1.0F, 2.0F, 3.0F});
  auto bytes = standard(C3dProcessor::Intel).build(h, values);
  const C3dFile f = parse_c3d(bytes, "short.c3d");
  expect_standard_points(f);
  EXPECT_TRUE(has_warning(f, "header says 5 frames"));
  EXPECT_TRUE(has_warning(f, "read 2"));
}

TEST(C3dQuirks, ParameterTypeOutsideTheFormatIsSkippedWithAWarning) {
  C3dBuilder b = standard(C3dProcessor::Intel);
  b.param(kPoint, "ODD", static_cast<C3dType>(3), {}, {std::byte{1}, std::byte{2}, std::byte{3}});
  b.int_param(kPoint, "AFTER", 7);
  C3dBuilder::Header h;
  h.points = 2;
  h.last_frame = 2;
  const C3dFile f = parse_c3d(b.build(h, kValues), "type.c3d");
  EXPECT_EQ(f.find("POINT", "ODD"), nullptr);
  ASSERT_NE(f.find("POINT", "AFTER"), nullptr);
  EXPECT_EQ(*f.find("POINT", "AFTER")->number(), 7.0);
  EXPECT_TRUE(has_warning(f, "has type 3"));
}

}  // namespace
}  // namespace legik
