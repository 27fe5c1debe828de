#include "solver/synthetic_trial.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace legik {
namespace {

constexpr double kExact = 1e-9;

Trial make(MarkerSet set, Motion motion, double seconds = 3.0, double noise_mm = 0.0,
           std::uint64_t seed = 1, double height = 1.75) {
  SynthOptions o;
  o.marker_set = set;
  o.motion = motion;
  o.seconds = seconds;
  o.rate = 100.0;
  o.noise_mm = noise_mm;
  o.seed = seed;
  o.height_m = height;
  return make_synthetic_trial(o);
}

Vec3 point(const Trial& t, std::size_t k, const std::string& label) {
  return to_vec(t.frame(k)[t.find(label).value()]);
}

//! The phase of the right leg at frame k (0 = right heel strike).
double phase_at(const Trial& t, std::size_t k, Motion motion) {
  const double cycles = static_cast<double>(k) / t.rate / gait_cycle_seconds(motion);
  return cycles - std::floor(cycles);
}

const std::vector<MarkerSet> kSets{MarkerSet::PluginGait, MarkerSet::OptitrackBaseline,
                                   MarkerSet::Rizzoli};

TEST(SyntheticTrial, EveryLabelOfEachMarkerSetIsPresent) {
  const std::vector<std::vector<std::string>> expected{
      {"LASI", "RASI", "LPSI", "RPSI", "SACR", "LTHI", "LKNE", "LTIB", "LANK", "LHEE", "LTOE",
       "RTHI", "RKNE", "RTIB", "RANK", "RHEE", "RTOE"},
      {"WaistLFront", "WaistRFront", "WaistLBack", "WaistRBack", "LThigh", "LKneeOut", "LShin",
       "LAnkleOut", "LHeel", "LToeOut", "LToeIn", "LToeTip", "RThigh", "RKneeOut", "RShin",
       "RAnkleOut", "RHeel", "RToeOut", "RToeIn", "RToeTip"},
      {"LASIS", "RASIS", "LPSIS", "RPSIS", "LGT", "LTH", "LLE", "LHF", "LTT", "LSK", "LLM", "LCA",
       "LVM", "LFM", "LDP1", "LME", "LMM", "LSM", "RGT", "RTH", "RLE", "RHF", "RTT", "RSK", "RLM",
       "RCA", "RVM", "RFM", "RDP1", "RME", "RMM", "RSM"},
  };
  for (std::size_t s = 0; s < kSets.size(); ++s) {
    const Trial t = make(kSets[s], Motion::Walk, 0.1);
    std::vector<std::string> want = expected[s];
    for (const auto& jc : joint_centre_labels()) want.push_back(jc);
    EXPECT_EQ(t.labels, want) << to_string(kSets[s]);
    EXPECT_EQ(std::set<std::string>(t.labels.begin(), t.labels.end()).size(), t.labels.size());
    EXPECT_EQ(t.markers.size(), t.frame_count * t.labels.size());
    EXPECT_EQ(t.frame_count, 10U);
    EXPECT_EQ(t.units, "m");
    EXPECT_EQ(t.first_frame, 1);
  }
  EXPECT_EQ(expected[1].size(), 20U);  // Motive's Baseline lower body: ten markers a side
}

TEST(SyntheticTrial, SameSeedSameTrialOtherSeedOtherNoise) {
  const Trial a = make(MarkerSet::Rizzoli, Motion::Jog, 2.0, 1.5, 42);
  const Trial b = make(MarkerSet::Rizzoli, Motion::Jog, 2.0, 1.5, 42);
  const Trial c = make(MarkerSet::Rizzoli, Motion::Jog, 2.0, 1.5, 43);
  ASSERT_EQ(a.markers.size(), b.markers.size());
  std::size_t differ_b = 0;
  std::size_t differ_c = 0;
  for (std::size_t i = 0; i < a.markers.size(); ++i) {
    const auto same = [](const Marker& p, const Marker& q) {
      return p.x == q.x && p.y == q.y && p.z == q.z;
    };
    differ_b += same(a.markers[i], b.markers[i]) ? 0 : 1;
    differ_c += same(a.markers[i], c.markers[i]) ? 0 : 1;
  }
  EXPECT_EQ(differ_b, 0U);
  // Every marker differs with another seed; the 8 joint centres per frame carry no noise.
  EXPECT_EQ(differ_c, a.markers.size() - 8 * a.frame_count);
}

TEST(SyntheticTrial, SegmentLengthsBetweenTrueJointCentresAreConstant) {
  for (const Motion motion : {Motion::Walk, Motion::Jog}) {
    for (const double height : {1.55, 1.75, 1.95}) {
      const Trial t = make(MarkerSet::PluginGait, motion, 2.5, 3.0, 9, height);
      const SegmentLengths len = segment_lengths(height);
      EXPECT_DOUBLE_EQ(len.thigh, 0.245 * height);
      EXPECT_DOUBLE_EQ(len.shank, 0.246 * height);
      for (std::size_t k = 0; k < t.frame_count; ++k) {
        EXPECT_NEAR((point(t, k, "LHJC") - point(t, k, "RHJC")).norm(), len.hip_width, kExact);
        for (const std::string side : {"L", "R"}) {
          EXPECT_NEAR((point(t, k, side + "HJC") - point(t, k, side + "KJC")).norm(), len.thigh, kExact);
          EXPECT_NEAR((point(t, k, side + "KJC") - point(t, k, side + "AJC")).norm(), len.shank, kExact);
          EXPECT_NEAR((point(t, k, side + "AJC") - point(t, k, side + "TJC")).norm(), len.foot, kExact);
        }
      }
    }
  }
}

//! The joint centres that fix a marker's segment: its origin first, then another point on it.
std::pair<Vec3, Vec3> segment_points(const Trial& t, std::size_t k, const MarkerDef& d) {
  const std::string s = d.side == Side::Right ? "R" : "L";
  switch (d.segment) {
    case Segment::Pelvis:
      return {0.5 * (point(t, k, "LHJC") + point(t, k, "RHJC")), point(t, k, "LHJC")};
    case Segment::Thigh:
      return {point(t, k, s + "HJC"), point(t, k, s + "KJC")};
    case Segment::Shank:
      return {point(t, k, s + "KJC"), point(t, k, s + "AJC")};
    case Segment::Foot:
      break;
  }
  return {point(t, k, s + "AJC"), point(t, k, s + "TJC")};
}

TEST(SyntheticTrial, MarkersSitAtTheirRigidOffsets) {
  const double height = 1.85;
  const double scale = height / 1.75;
  for (const MarkerSet set : kSets) {
    const Trial t = make(set, Motion::Jog, 1.5, 0.0, 1, height);
    for (const MarkerDef& d : marker_definitions(set)) {
      const auto [origin0, other0] = segment_points(t, 0, d);
      const double to_other = (point(t, 0, d.label) - other0).norm();
      for (std::size_t k = 0; k < t.frame_count; ++k) {
        const auto [origin, other] = segment_points(t, k, d);
        EXPECT_NEAR((point(t, k, d.label) - origin).norm(), d.offset.norm() * scale, kExact)
            << d.label << " frame " << k;
        EXPECT_NEAR((point(t, k, d.label) - other).norm(), to_other, kExact) << d.label;
      }
    }
  }
}

TEST(SyntheticTrial, MarkersAreOnTheAnatomicalSide) {
  const Trial t = make(MarkerSet::OptitrackBaseline, Motion::Walk, 1.1);
  for (std::size_t k = 0; k < t.frame_count; ++k) {
    // Y is the subject's left: lateral knee markers lie outside the knee joint centres.
    EXPECT_GT(point(t, k, "LKneeOut").y(), point(t, k, "LKJC").y());
    EXPECT_LT(point(t, k, "RKneeOut").y(), point(t, k, "RKJC").y());
    EXPECT_GT(point(t, k, "WaistLFront").x(), point(t, k, "WaistLBack").x());
    EXPECT_GT(point(t, k, "LToeTip").x(), point(t, k, "LHeel").x());
  }
}

double deg_between(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
         std::numbers::pi;
}

TEST(SyntheticTrial, JointAnglesFollowTheTextbookRanges) {
  struct Range {
    double lo, hi;
  };
  const auto range_of = [](Motion m, auto field) {
    Range r{1e9, -1e9};
    for (int i = 0; i < 1000; ++i) {
      const double v = field(gait_angles(m, i / 1000.0));
      r = {std::min(r.lo, v), std::max(r.hi, v)};
    }
    return r;
  };
  const auto hip = [](const JointAngles& a) { return a.hip_flexion; };
  const auto knee = [](const JointAngles& a) { return a.knee_flexion; };
  const auto ankle = [](const JointAngles& a) { return a.ankle_dorsiflexion; };
  const Range walk_hip = range_of(Motion::Walk, hip);
  EXPECT_NEAR(walk_hip.hi, 30.0, 2.0);
  EXPECT_NEAR(walk_hip.lo, -10.0, 2.0);
  const Range walk_knee = range_of(Motion::Walk, knee);
  EXPECT_GE(walk_knee.lo, 0.0);
  EXPECT_LE(walk_knee.lo, 6.0);
  EXPECT_NEAR(walk_knee.hi, 60.0, 3.0);
  const Range walk_ankle = range_of(Motion::Walk, ankle);
  EXPECT_GE(walk_ankle.lo, -16.0);
  EXPECT_LE(walk_ankle.hi, 16.0);
  // The stance-phase knee bump: flexes to 12-25° in loading response, then extends again.
  double bump = 0.0;
  for (int i = 5; i < 30; ++i) bump = std::max(bump, gait_angles(Motion::Walk, i / 100.0).knee_flexion);
  EXPECT_GT(bump, 12.0);
  EXPECT_LT(bump, 25.0);
  EXPECT_LT(gait_angles(Motion::Walk, 0.40).knee_flexion, bump - 8.0);
  // Jogging moves through larger ranges.
  EXPECT_GT(range_of(Motion::Jog, hip).hi, walk_hip.hi + 5.0);
  EXPECT_GT(range_of(Motion::Jog, knee).hi, 80.0);
  EXPECT_GT(range_of(Motion::Jog, ankle).hi - range_of(Motion::Jog, ankle).lo,
            walk_ankle.hi - walk_ankle.lo);
}

TEST(SyntheticTrial, KneeAngleOfTheJointCentresIsTheCurve) {
  const Trial t = make(MarkerSet::PluginGait, Motion::Walk, 2.2);
  for (std::size_t k = 0; k < t.frame_count; ++k) {
    const double phase = phase_at(t, k, Motion::Walk);
    for (const auto& [side, leg_phase] : {std::pair{"R", phase}, std::pair{"L", phase + 0.5}}) {
      const std::string s = side;
      const double inner = deg_between(point(t, k, s + "HJC") - point(t, k, s + "KJC"),
                                       point(t, k, s + "AJC") - point(t, k, s + "KJC"));
      EXPECT_NEAR(180.0 - inner, gait_angles(Motion::Walk, leg_phase).knee_flexion, 1e-6)
          << side << " frame " << k;
    }
  }
}

TEST(SyntheticTrial, RightAndLeftAreHalfACycleApart) {
  const JointAngles r = gait_angles(Motion::Walk, 0.2);
  const JointAngles l = gait_angles(Motion::Walk, 0.7);
  const Trial t = make(MarkerSet::PluginGait, Motion::Walk, 3.0);
  const std::size_t half = 55;  // 0.55 s = half of the 1.1 s stride at 100 Hz
  for (std::size_t k = 0; k + half < t.frame_count; k += 7) {
    const Vec3 pelvis = 0.5 * (point(t, k, "LHJC") + point(t, k, "RHJC"));
    const Vec3 pelvis_h = 0.5 * (point(t, k + half, "LHJC") + point(t, k + half, "RHJC"));
    // The right ankle's height now is the left ankle's height half a stride later.
    EXPECT_NEAR(point(t, k, "RAJC").z() - pelvis.z(), point(t, k + half, "LAJC").z() - pelvis_h.z(), 1e-6);
  }
  EXPECT_NEAR(r.knee_flexion, gait_angles(Motion::Walk, 1.2).knee_flexion, 1e-9);
  EXPECT_NE(r.knee_flexion, l.knee_flexion);
}

TEST(SyntheticTrial, GaitIsPeriodic) {
  for (const Motion motion : {Motion::Walk, Motion::Jog}) {
    SynthOptions o;
    o.motion = motion;
    o.rate = motion == Motion::Walk ? 100.0 : 125.0;  // a whole number of frames per stride
    o.seconds = 4.0;
    const Trial t = make_synthetic_trial(o);
    const auto period = static_cast<std::size_t>(std::lround(gait_cycle_seconds(motion) * o.rate));
    const double stride = point(t, period, "LHJC").x() - point(t, 0, "LHJC").x();
    EXPECT_GT(stride, motion == Motion::Walk ? 1.0 : 1.4);
    EXPECT_LT(stride, motion == Motion::Walk ? 1.6 : 2.4);
    for (std::size_t k = 0; k + period < t.frame_count; ++k) {
      for (std::size_t p = 0; p < t.labels.size(); ++p) {
        const Vec3 now = to_vec(t.frame(k)[p]);
        const Vec3 later = to_vec(t.frame(k + period)[p]);
        EXPECT_NEAR((later - now - Vec3(stride, 0, 0)).norm(), 0.0, 1e-6) << t.labels[p] << " " << k;
      }
    }
  }
}

TEST(SyntheticTrial, HeelRestsOnTheFloorInStanceAndLiftsInSwing) {
  const Trial t = make(MarkerSet::PluginGait, Motion::Walk, 4.4);
  const double ankle_height = 0.039 * 1.75;
  for (std::size_t k = 0; k < t.frame_count; ++k) {
    const double phase = phase_at(t, k, Motion::Walk);
    for (const std::string s : {"L", "R"}) {
      EXPECT_GT(point(t, k, s + "HEE").z(), 0.0);  // nothing below the floor
      EXPECT_GT(point(t, k, s + "TOE").z(), 0.0);
    }
    if (phase > 0.15 && phase < 0.28) {  // right foot flat
      EXPECT_NEAR(point(t, k, "RHEE").z(), 0.035, 0.01) << k;
      EXPECT_NEAR(point(t, k, "RAJC").z(), ankle_height, 0.005) << k;
      EXPECT_LT(point(t, k, "RHEE").z(), point(t, k, "LHEE").z());
    }
    if (phase > 0.62 && phase < 0.75) {  // right swing
      EXPECT_GT(point(t, k, "RHEE").z(), 0.15) << k;
    }
  }
}

TEST(SyntheticTrial, JoggingHasAFlightPhase) {
  const Trial t = make(MarkerSet::PluginGait, Motion::Jog, 2.88);
  double lowest_in_flight = 1.0;
  double lowest_in_stance = 1.0;
  for (std::size_t k = 0; k < t.frame_count; ++k) {
    double low = 1.0;
    for (const char* l : {"LHEE", "LTOE", "RHEE", "RTOE"}) low = std::min(low, point(t, k, l).z());
    const double phase = phase_at(t, k, Motion::Jog);
    if (std::fabs(phase - 0.44) < 0.02) lowest_in_flight = std::min(lowest_in_flight, low);
    if (std::fabs(phase - 0.15) < 0.03) lowest_in_stance = std::min(lowest_in_stance, low);
  }
  EXPECT_LT(lowest_in_stance, 0.04);
  EXPECT_GT(lowest_in_flight, lowest_in_stance + 0.02);
}

TEST(SyntheticTrial, NoiseStatisticsMatchNoiseMm) {
  const Trial clean = make(MarkerSet::Rizzoli, Motion::Walk, 5.0, 0.0, 5);
  const Trial noisy = make(MarkerSet::Rizzoli, Motion::Walk, 5.0, 2.0, 5);
  const std::size_t markers = marker_definitions(MarkerSet::Rizzoli).size();
  double sum = 0.0;
  double sum_sq = 0.0;
  std::size_t within_sigma = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < clean.frame_count; ++k) {
    for (std::size_t p = 0; p < clean.labels.size(); ++p) {
      const Vec3 d = to_vec(noisy.frame(k)[p]) - to_vec(clean.frame(k)[p]);
      if (p >= markers) {
        EXPECT_EQ(d.norm(), 0.0) << "joint centres are exact";
        continue;
      }
      for (int c = 0; c < 3; ++c) {
        const double mm = d[c] * 1e3;
        sum += mm;
        sum_sq += mm * mm;
        within_sigma += std::fabs(mm) < 2.0 ? 1 : 0;
        ++n;
      }
    }
  }
  const double mean = sum / static_cast<double>(n);
  const double sd = std::sqrt(sum_sq / static_cast<double>(n) - mean * mean);
  EXPECT_EQ(n, clean.frame_count * markers * 3);
  EXPECT_NEAR(mean, 0.0, 0.05);
  EXPECT_NEAR(sd, 2.0, 0.04);
  EXPECT_NEAR(static_cast<double>(within_sigma) / static_cast<double>(n), 0.6827, 0.01);
}

TEST(SyntheticTrial, OptionsOutOfRangeNameTheOption) {
  const auto message = [](auto edit) {
    SynthOptions o;
    edit(o);
    try {
      (void)make_synthetic_trial(o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message([](SynthOptions& o) { o.seconds = 0.0; }).find("seconds"), std::string::npos);
  EXPECT_NE(message([](SynthOptions& o) { o.seconds = NAN; }).find("seconds"), std::string::npos);
  EXPECT_NE(message([](SynthOptions& o) { o.rate = 0.5; }).find("rate"), std::string::npos);
  EXPECT_NE(message([](SynthOptions& o) { o.rate = 1e5; }).find("rate"), std::string::npos);
  EXPECT_NE(message([](SynthOptions& o) { o.noise_mm = -1.0; }).find("noise_mm"), std::string::npos);
  EXPECT_NE(message([](SynthOptions& o) { o.height_m = 3.0; }).find("height_m"), std::string::npos);
  EXPECT_NE(message([](SynthOptions& o) { o.seconds = 3600; o.rate = 10000; }).find("frames"),
            std::string::npos);
  EXPECT_EQ(message([](SynthOptions& o) { o.seconds = 0.01; }), "");
}

TEST(SyntheticTrial, NamesRoundTrip) {
  for (const MarkerSet set : kSets) EXPECT_EQ(parse_marker_set(to_string(set)), set);
  EXPECT_FALSE(parse_marker_set("vicon").has_value());
  EXPECT_EQ(parse_motion("jog"), Motion::Jog);
  EXPECT_EQ(parse_motion(to_string(Motion::Walk)), Motion::Walk);
  EXPECT_FALSE(parse_motion("run").has_value());
}

}  // namespace
}  // namespace legik
