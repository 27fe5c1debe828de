// Conformance over every C3D file in the shared data set against reference.jsonl (an
// independent decoder's reading): counts, labels, first frame, rate, and the points at mid_frame.
#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "protocol/c3d_file.hpp"
#include "protocol/file_error.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

constexpr std::size_t kSharedC3dFiles = 72;

std::vector<nlohmann::json> reference_rows(const std::filesystem::path& dir) {
  std::ifstream in(dir / "reference.jsonl");
  std::vector<nlohmann::json> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) rows.push_back(nlohmann::json::parse(line));
  }
  return rows;
}

bool is_c3d(const std::filesystem::path& p) {
  auto ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".c3d";
}

//! Checks the points of one frame; the reference gives raw X/Y/Z/residual (null = NaN stored).
void expect_mid_frame(const C3dFile& f, const nlohmann::json& row) {
  const auto k = row.at("mid_frame").get<std::size_t>();
  const auto& mid = row.at("mid");
  ASSERT_LT(k, f.frame_count);
  ASSERT_EQ(mid.size(), f.point_count);
  const bool is_float = f.storage == C3dStorage::Float;
  for (std::size_t p = 0; p < f.point_count; ++p) {
    const C3dSample& s = f.sample(k, p);
    const std::array<float, 4> ours{s.x, s.y, s.z, s.residual};
    for (std::size_t c = 0; c < 4; ++c) {
      const auto& ref = mid[p][c];
      if (ref.is_null()) {
        EXPECT_TRUE(std::isnan(ours[c])) << "point " << p << " coord " << c;
        continue;
      }
      const double r = ref.get<double>();
      if (c == 3) {
        EXPECT_EQ(r < 0.0, !s.valid()) << "validity of point " << p;
        continue;
      }
      const double tol = is_float ? 1e-5 * std::max(1.0, std::fabs(r)) : 1e-3;
      EXPECT_NEAR(ours[c], r, tol) << "point " << p << " coord " << c;
    }
  }
}

void expect_matches(const C3dFile& f, const nlohmann::json& row) {
  EXPECT_EQ(f.point_count, row.at("points").get<std::size_t>());
  EXPECT_EQ(f.frame_count, row.at("frames").get<std::size_t>());
  EXPECT_EQ(f.first_frame, row.at("first_frame").get<std::int64_t>());
  EXPECT_NEAR(f.rate, row.at("rate").get<double>(), 1e-3);
  const auto proc = row.at("processor").get<int>();
  EXPECT_EQ(f.processor, proc == 84 ? C3dProcessor::Intel
                         : proc == 85 ? C3dProcessor::Dec
                                      : C3dProcessor::Mips);
  EXPECT_EQ(f.storage == C3dStorage::Float, row.at("scale").get<double>() < 0.0);
  // The reference lists the labels present, truncated to the point count.
  const auto ref_labels = row.at("labels").get<std::vector<std::string>>();
  auto labels = f.point_labels();
  labels.resize(ref_labels.size());
  EXPECT_EQ(labels, ref_labels);
  if (ref_labels.size() < f.point_count) {
    for (std::size_t i = ref_labels.size(); i < f.point_count; ++i) EXPECT_EQ(f.point_labels()[i], "");
  }
  if (f.frame_count > 0) expect_mid_frame(f, row);
}

TEST(C3dConformance, EveryFileMatchesTheReference) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "c3d";
  const auto rows = reference_rows(dir);
  ASSERT_EQ(rows.size(), kSharedC3dFiles);
  std::size_t ok = 0;
  std::size_t rejected = 0;
  for (const auto& row : rows) {
    const auto file = row.at("file").get<std::string>();
    SCOPED_TRACE(file);
    if (!row.at("ok").get<bool>()) {
      try {
        (void)read_c3d(dir / file);
        ADD_FAILURE() << "expected a FileError";
      } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
        EXPECT_TRUE(e.offset().has_value());
        ++rejected;
      }
      continue;
    }
    const C3dFile f = read_c3d(dir / file);
    expect_matches(f, row);
    ++ok;
  }
  EXPECT_EQ(ok + rejected, kSharedC3dFiles);
  EXPECT_EQ(rejected, 1U);
}

// The reference counts a sample valid when its residual is >= 0 and its coordinates are numbers
// (it does not apply the (0,0,0) rule that to_trial adds; see test_c3d_trial).
TEST(C3dConformance, ValidFrameCountsPerPointMatchTheReference) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "c3d";
  for (const auto& row : reference_rows(dir)) {
    if (!row.at("ok").get<bool>()) continue;
    const auto file = row.at("file").get<std::string>();
    SCOPED_TRACE(file);
    const C3dFile f = read_c3d(dir / file);
    const auto valid = row.at("valid").get<std::vector<std::size_t>>();
    ASSERT_EQ(valid.size(), f.point_count);
    for (std::size_t p = 0; p < f.point_count; ++p) {
      std::size_t n = 0;
      for (std::size_t k = 0; k < f.frame_count; ++k) {
        const C3dSample& s = f.sample(k, p);
        n += s.valid() && !std::isnan(s.x) && !std::isnan(s.y) && !std::isnan(s.z) ? 1 : 0;
      }
      EXPECT_EQ(n, valid[p]) << "point " << p;
    }
  }
}

TEST(C3dConformance, EventGroupEventsAreRead) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const C3dFile f = read_c3d(data / "c3d" / "btk" / "PiG" / "PiG_Motion-FlatFoot-Full.c3d");
  ASSERT_FALSE(f.events.empty());
  EXPECT_EQ(f.events[0].label, "Foot Strike");
  EXPECT_EQ(f.events[0].context, "Left");
  EXPECT_NEAR(f.events[0].time, 3.05, 1e-4);
  EXPECT_FALSE(f.events[0].from_header);
}

TEST(C3dConformance, DirectoryHoldsExactlyTheReferencedFiles) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "c3d";
  std::set<std::string> on_disk;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && is_c3d(e.path())) {
      on_disk.insert(std::filesystem::relative(e.path(), dir).generic_string());
    }
  }
  std::set<std::string> referenced;
  for (const auto& row : reference_rows(dir)) referenced.insert(row.at("file").get<std::string>());
  EXPECT_EQ(on_disk.size(), kSharedC3dFiles);
  EXPECT_EQ(on_disk, referenced);
}

TEST(C3dConformance, SixEncodingsOfOneTrialDecodeToTheSamePoints) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "c3d" / "c3dorg" / "sample01";
  const C3dFile base = read_c3d(dir / "Eb015pr.c3d");
  std::set<std::pair<C3dProcessor, C3dStorage>> seen;
  for (const char* name : {"Eb015pi.c3d", "Eb015pr.c3d", "Eb015si.c3d", "Eb015sr.c3d",
                           "Eb015vi.c3d", "Eb015vr.c3d"}) {
    SCOPED_TRACE(name);
    const C3dFile f = read_c3d(dir / name);
    seen.insert({f.processor, f.storage});
    ASSERT_EQ(f.point_count, base.point_count);
    ASSERT_EQ(f.frame_count, base.frame_count);
    EXPECT_EQ(f.point_labels(), base.point_labels());
    std::size_t compared = 0;
    for (std::size_t i = 0; i < f.points.size(); ++i) {
      const auto& a = f.points[i];
      const auto& b = base.points[i];
      EXPECT_EQ(a.valid(), b.valid());
      if (!a.valid()) continue;
      // Integer encodings quantise to |scale| = 1/12 mm.
      EXPECT_NEAR(a.x, b.x, 1e-3);
      EXPECT_NEAR(a.y, b.y, 1e-3);
      EXPECT_NEAR(a.z, b.z, 1e-3);
      ++compared;
    }
    EXPECT_GT(compared, f.points.size() / 2);
    // The header event block decodes the same in every processor format.
    ASSERT_EQ(f.events.size(), 3U);
    EXPECT_EQ(f.events[0].label, "RIC");
    EXPECT_EQ(f.events[1].label, "RHS");
    EXPECT_NEAR(f.events[1].time, 5.4, 1e-5);
    EXPECT_TRUE(f.events[2].from_header);
  }
  EXPECT_EQ(seen.size(), 6U) << "every processor x storage combination";
}

}  // namespace
}  // namespace legik
