// Writer round trips: every shared file and synthetic trials, write → read → identical.
#include <cstring>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "protocol/file_error.hpp"
#include "tests/protocol/c3d_test_util.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

//! The parameters the writer rewrites to match the written layout.
bool rewritten(std::string_view group, std::string_view name) {
  static const std::set<std::pair<std::string, std::string>> kRewritten = {
      {"POINT", "USED"}, {"POINT", "DATA_START"}, {"POINT", "FRAMES"},
      {"POINT", "SCALE"}, {"POINT", "RATE"}, {"ANALOG", "USED"}};
  return kRewritten.count({std::string(group), std::string(name)}) > 0;
}

std::vector<const C3dParameter*> kept(const C3dGroup& g) {
  std::vector<const C3dParameter*> out;
  for (const auto& p : g.parameters) {
    if (!rewritten(g.name, p.name)) out.push_back(&p);
  }
  return out;
}

//! Same groups (in order, duplicates included) with the same parameters, apart from the layout
//! parameters the writer sets.
void expect_same_parameters(const C3dFile& a, const C3dFile& b) {
  ASSERT_LE(a.groups.size(), b.groups.size());
  for (std::size_t k = 0; k < a.groups.size(); ++k) {
    const auto& g = a.groups[k];
    const auto& h = b.groups[k];
    EXPECT_EQ(g.name, h.name);
    EXPECT_EQ(g.id, h.id);
    EXPECT_EQ(g.description, h.description);
    EXPECT_EQ(g.locked, h.locked);
    const auto ps = kept(g);
    const auto qs = kept(h);
    ASSERT_EQ(ps.size(), qs.size()) << g.name;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const auto& p = *ps[i];
      const auto& q = *qs[i];
      SCOPED_TRACE(g.name + ":" + p.name);
      EXPECT_EQ(p.name, q.name);
      EXPECT_EQ(p.type, q.type);
      EXPECT_EQ(p.dimensions, q.dimensions);
      EXPECT_TRUE(p.data == q.data);
      EXPECT_EQ(p.locked, q.locked);
      EXPECT_EQ(p.description, q.description);
    }
  }
}

void expect_round_trip(const C3dFile& f) {
  const auto bytes = encode_c3d(f);
  const C3dFile g = parse_c3d(bytes, "written.c3d");
  EXPECT_EQ(g.processor, C3dProcessor::Intel);
  EXPECT_EQ(g.storage, C3dStorage::Float);
  EXPECT_EQ(g.point_count, f.point_count);
  EXPECT_EQ(g.frame_count, f.frame_count);
  EXPECT_EQ(g.first_frame, f.first_frame);
  EXPECT_EQ(g.analog_words_per_frame, f.analog_words_per_frame);
  EXPECT_EQ(g.analog_samples_per_frame, f.analog_samples_per_frame);
  EXPECT_FLOAT_EQ(static_cast<float>(g.rate), static_cast<float>(f.rate));
  EXPECT_EQ(g.point_labels(), f.point_labels());
  EXPECT_EQ(g.point_units(), f.point_units());
  test::expect_same_samples(f, g);
  expect_same_parameters(f, g);
  ASSERT_EQ(g.events.size(), f.events.size());
  for (std::size_t i = 0; i < f.events.size(); ++i) {
    EXPECT_EQ(g.events[i].label, f.events[i].label);
    EXPECT_FLOAT_EQ(static_cast<float>(g.events[i].time), static_cast<float>(f.events[i].time));
  }
  // The layout parameters of the written file agree with its header.
  EXPECT_EQ(g.find("POINT", "USED")->number(), static_cast<double>(g.point_count));
  EXPECT_EQ(g.find("POINT", "DATA_START")->number(),
            static_cast<double>(2 + (bytes.size() - 512 - g.frame_count *
                                                         (g.point_count * 16 + g.analog_words_per_frame * 4)) /
                                        512));
  // A second write of what was read is byte-identical: the writer is a fixed point.
  EXPECT_TRUE(encode_c3d(g) == bytes);
}

TEST(C3dRoundTrip, EverySharedFileSurvivesWriteAndRead) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  std::size_t n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(data / "c3d")) {
    if (!e.is_regular_file() || e.file_size() == 0) continue;
    auto ext = e.path().extension().string();
    if (ext != ".c3d" && ext != ".C3D") continue;
    SCOPED_TRACE(e.path().string());
    expect_round_trip(read_c3d(e.path()));
    ++n;
  }
  EXPECT_EQ(n, 71U);
}

TEST(C3dRoundTrip, SyntheticTrialSurvivesWriteAndRead) {
  const Trial t = test::synthetic_trial(12, 300);
  const C3dFile f = c3d_from_trial(t);
  expect_round_trip(f);
  const Trial back = to_trial(parse_c3d(encode_c3d(f), "synthetic.c3d"));
  ASSERT_EQ(back.labels, t.labels);
  ASSERT_EQ(back.frame_count, t.frame_count);
  EXPECT_EQ(back.units, "mm");
  for (std::size_t i = 0; i < t.markers.size(); ++i) {
    ASSERT_EQ(back.markers[i].valid(), t.markers[i].valid()) << i;
    if (!t.markers[i].valid()) continue;
    // float storage in mm: relative precision ~6e-8, i.e. below a micrometre here.
    EXPECT_NEAR(back.markers[i].x, t.markers[i].x, 1e-6);
    EXPECT_NEAR(back.markers[i].y, t.markers[i].y, 1e-6);
    EXPECT_NEAR(back.markers[i].z, t.markers[i].z, 1e-6);
  }
}

TEST(C3dRoundTrip, TrialLongerThan65535FramesKeepsItsFrameCount) {
  const Trial t = test::synthetic_trial(2, 70000);
  const C3dFile f = c3d_from_trial(t);
  const C3dFile g = parse_c3d(encode_c3d(f), "long.c3d");
  EXPECT_EQ(g.frame_count, 70000U);
  EXPECT_EQ(g.first_frame, 1);
  test::expect_same_samples(f, g);
}

TEST(C3dRoundTrip, AddedPointsGetLabelsInContinuationParameters) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  C3dFile f = read_c3d(data / "c3d" / "btk" / "PiG" / "PiG_Motion-FlatFoot-Full.c3d");
  ASSERT_EQ(f.point_units(), "mm");
  const std::size_t before = f.point_count;  // 193
  std::vector<std::string> labels;
  std::vector<Marker> markers;
  for (std::size_t i = 0; i < 70; ++i) labels.push_back("X" + std::to_string(i) + "_fabrik");
  for (std::size_t k = 0; k < f.frame_count; ++k) {
    for (std::size_t i = 0; i < labels.size(); ++i) {
      markers.push_back(i == 5 ? Marker::missing() : Marker{0.001 * static_cast<double>(k), 1.0, -0.5});
    }
  }
  const std::vector<std::string> descriptions(labels.size(), "added by test");
  const auto old_labels = f.point_labels();
  add_points(f, labels, descriptions, markers);
  const C3dFile g = parse_c3d(encode_c3d(f), "added.c3d");
  ASSERT_EQ(g.point_count, before + 70);
  EXPECT_TRUE(g.warnings.empty() || g.warnings.front().find("POINT:") == std::string::npos);
  EXPECT_NE(g.find("POINT", "LABELS2"), nullptr);
  const auto all = g.point_labels();
  EXPECT_TRUE(std::equal(old_labels.begin(), old_labels.end(), all.begin()));
  EXPECT_EQ(all[before], "X0_fabrik");
  EXPECT_EQ(all.back(), "X69_fabrik");
  EXPECT_EQ(g.point_descriptions().back(), "added by test");
  const std::size_t k = 10;
  EXPECT_FLOAT_EQ(g.sample(k, before).x, 10.0F);  // 0.010 m in mm
  EXPECT_FLOAT_EQ(g.sample(k, before).y, 1000.0F);
  EXPECT_FLOAT_EQ(g.sample(k, before).z, -500.0F);
  EXPECT_FALSE(g.sample(k, before + 5).valid());
  for (std::size_t p = 0; p < before; ++p) {
    EXPECT_TRUE(test::same_bits(g.sample(k, p).x, f.sample(k, p).x));
  }
}

TEST(C3dRoundTrip, AddPointsRejectsMismatchedSizes) {
  C3dFile f = c3d_from_trial(test::synthetic_trial(3, 10));
  const std::vector<std::string> labels = {"A", "B"};
  const std::vector<Marker> markers(19);
  EXPECT_THROW(add_points(f, labels, {}, markers), std::invalid_argument);
}

TEST(C3dRoundTrip, WriteReplacesTheFileAndLeavesNoTemporary) {
  const auto dir = test::scratch_dir("c3d_write");
  const auto path = dir / "out file.c3d";
  {
    std::ofstream old(path);
    old << "old contents";
  }
  const C3dFile f = c3d_from_trial(test::synthetic_trial(4, 50));
  write_c3d(f, path);
  const C3dFile g = read_c3d(path);
  EXPECT_EQ(g.frame_count, 50U);
  test::expect_same_samples(f, g);
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1U);
}

TEST(C3dRoundTrip, WriteIntoAMissingDirectoryFailsNamingTheFile) {
  const auto dir = test::scratch_dir("c3d_write_missing");
  const auto path = dir / "no" / "such" / "out.c3d";
  try {
    write_c3d(c3d_from_trial(test::synthetic_trial(1, 5)), path);
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("out.c3d"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace legik
