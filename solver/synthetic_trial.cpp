#include "solver/synthetic_trial.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace legik {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;
//! The height the anatomical offsets are given at; other heights scale them by H / 1.75.
constexpr double kReferenceHeight = 1.75;

//! The shape parameters of one gait (angles in degrees, phases in stride cycles).
struct GaitProfile {
  double cycle_s;
  double stance;
  std::array<double, 5> hip;  // Fourier series: c0 + c1 cos 2πφ + s1 sin 2πφ + c2 cos 4πφ + s2 sin 4πφ
  double adduction_amp;                 // peaks in loading response (φ = 0.15)
  double knee_base;
  std::array<double, 3> knee_load;   // {degrees, phase, kappa}: the stance-phase bump
  std::array<double, 3> knee_swing;  // the swing-phase peak
  std::array<std::array<double, 3>, 4> ankle;  // four bumps: heel rocker, dorsi, push-off, swing
  //! Foot-flat window {ramp up from, flat from, flat until, ramp down until}: there the ankle
  //! angle is the one that keeps the foot level, so the sole rests on the floor in mid-stance.
  std::array<double, 4> foot_flat;
  double tilt_deg, tilt_amp_deg, obliquity_deg, yaw_deg;
  double sway_m, flight_lift_m;
};

// Textbook walking (Perry; Winter): hip +30/-10, knee 5-18-5-60, ankle -5/+10/-15/0.
constexpr GaitProfile kWalk{1.1,
                            0.60,
                            {12.5, 19.05, -2.32, -3.42, -2.09},
                            5.0,
                            3.0, {15.0, 0.15, 10.0}, {57.0, 0.72, 3.0},
                            {{{-6.0, 0.06, 80.0}, {12.0, 0.42, 8.0}, {-15.0, 0.62, 40.0}, {3.0, 0.85, 8.0}}},
                            {0.04, 0.12, 0.30, 0.38},
                            8.0, 1.0, 4.0, 4.0,
                            0.020, 0.0};
// Jogging: larger ranges, 38 % stance, two flight phases per stride.
constexpr GaitProfile kJog{0.72,
                           0.38,
                           {18.47, 24.08, -10.17, -4.41, 1.23},
                           7.0,
                           10.0, {25.0, 0.15, 10.0}, {80.0, 0.68, 3.0},
                           {{{-8.0, 0.03, 80.0}, {18.0, 0.20, 12.0}, {-20.0, 0.42, 40.0}, {5.0, 0.80, 8.0}}},
                           {0.02, 0.08, 0.18, 0.26},
                           12.0, 3.0, 5.0, 6.0,
                           0.012, 0.05};

const GaitProfile& profile(Motion motion) { return motion == Motion::Jog ? kJog : kWalk; }

//! A smooth periodic bump (von Mises shape): 1 at phase `at`, width set by kappa.
double bump(double phase, const std::array<double, 3>& b) {
  return b[0] * std::exp(b[2] * (std::cos(kTwoPi * (phase - b[1])) - 1.0));
}

double wrap(double phase) { return phase - std::floor(phase); }

double smoothstep(double from, double to, double x) {
  const double u = std::clamp((x - from) / (to - from), 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

//! 1 inside the foot-flat window, 0 outside, smooth ramps between.
double foot_flat_weight(const GaitProfile& g, double phase) {
  const auto& w = g.foot_flat;
  return smoothstep(w[0], w[1], phase) * (1.0 - smoothstep(w[2], w[3], phase));
}

//! Pelvis anterior tilt (degrees), twice per stride.
double pelvis_tilt(const GaitProfile& g, double phase) {
  return g.tilt_deg + g.tilt_amp_deg * std::cos(2.0 * kTwoPi * phase);
}

Mat3 rot_x(double deg) { return Eigen::AngleAxisd(deg * kDeg, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rot_y(double deg) { return Eigen::AngleAxisd(deg * kDeg, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rot_z(double deg) { return Eigen::AngleAxisd(deg * kDeg, Vec3::UnitZ()).toRotationMatrix(); }

//! Foot points (foot frame, metres at 1.75 m): the toe joint and the two sole contact points.
const Vec3 kToeJoint(0.135, 0.0, -0.046);
const std::array<Vec3, 2> kSole{Vec3(-0.055, 0.0, -0.068), Vec3(0.170, 0.0, -0.068)};

//! One leg's joint centres and segment orientations in the world.
struct LegPose {
  Vec3 hip, knee, ankle, toe;
  Mat3 thigh, shank, foot;
};

struct BodyPose {
  Vec3 pelvis_origin;
  Mat3 pelvis;
  std::array<LegPose, 2> legs;  // [0] left, [1] right
};

//! Forward kinematics of the joint-centre skeleton at one instant (pelvis origin at `origin`).
class Skeleton {
 public:
  Skeleton(Motion motion, double height_m)
      : gait_(profile(motion)), motion_(motion), scale_(height_m / kReferenceHeight),
        lengths_(segment_lengths(height_m)) {}

  [[nodiscard]] BodyPose pose(double phase, const Vec3& origin) const {
    const GaitProfile& g = gait_;
    BodyPose b;
    b.pelvis = rot_z(g.yaw_deg * std::cos(kTwoPi * phase)) *
               rot_y(pelvis_tilt(g, phase)) *
               rot_x(-g.obliquity_deg * std::sin(kTwoPi * (phase + 0.05)));
    b.pelvis_origin = origin;
    b.legs[0] = leg(b, Side::Left, wrap(phase + 0.5));
    b.legs[1] = leg(b, Side::Right, phase);
    return b;
  }

  //! Height of the lowest sole point above the pelvis origin's level (negative: below it).
  [[nodiscard]] double lowest_sole(const BodyPose& b) const {
    double low = std::numeric_limits<double>::infinity();
    for (const auto& l : b.legs) {
      for (const auto& s : kSole) low = std::min(low, (l.ankle + l.foot * (s * scale_)).z());
    }
    return low;
  }

  [[nodiscard]] double scale() const noexcept { return scale_; }
  [[nodiscard]] const GaitProfile& gait() const noexcept { return gait_; }

  //! World x of sole point `s` of leg `i`.
  [[nodiscard]] double sole_x(const BodyPose& b, std::size_t i, std::size_t s) const {
    const LegPose& l = b.legs[i];
    return (l.ankle + l.foot * (kSole[s] * scale_)).x();
  }
  //! The sole point of leg `i` that is lowest (the one that rests on the floor).
  [[nodiscard]] static std::size_t contact_point(const BodyPose& b, std::size_t i) {
    const Mat3& foot = b.legs[i].foot;
    return (foot * kSole[0]).z() <= (foot * kSole[1]).z() ? 0 : 1;
  }

 private:
  [[nodiscard]] LegPose leg(const BodyPose& b, Side side, double phase) const {
    const JointAngles a = gait_angles(motion_, phase);
    const double lateral = side == Side::Left ? 1.0 : -1.0;
    LegPose l;
    l.hip = b.pelvis_origin + b.pelvis * Vec3(0.0, lateral * 0.5 * lengths_.hip_width, 0.0);
    // Adduction swings the knee towards the midline: +y for the right leg, -y for the left.
    l.thigh = b.pelvis * rot_y(-a.hip_flexion) * rot_x(-lateral * a.hip_adduction);
    l.knee = l.hip + l.thigh * Vec3(0.0, 0.0, -lengths_.thigh);
    l.shank = l.thigh * rot_y(a.knee_flexion);
    l.ankle = l.knee + l.shank * Vec3(0.0, 0.0, -lengths_.shank);
    l.foot = l.shank * rot_y(-a.ankle_dorsiflexion);
    l.toe = l.ankle + l.foot * (kToeJoint * scale_);
    return l;
  }

  GaitProfile gait_;
  Motion motion_;
  double scale_;
  SegmentLengths lengths_;
};

//! The feet's pull on the pelvis at `phase`: {stance-weighted mean speed (metres per stride
//! cycle) at which the contact points move backwards relative to the pelvis, total weight}.
std::pair<double, double> stance_velocity(const Skeleton& sk, double phase, double h) {
  const BodyPose before = sk.pose(wrap(phase - h), Vec3::Zero());
  const BodyPose now = sk.pose(phase, Vec3::Zero());
  const BodyPose after = sk.pose(wrap(phase + h), Vec3::Zero());
  double weighted = 0.0;
  double weights = 0.0;
  for (std::size_t i = 0; i < 2; ++i) {
    const double local = wrap(phase + (i == 0 ? 0.5 : 0.0));  // leg i's own phase
    if (local >= sk.gait().stance) continue;
    const double w = std::pow(std::sin(std::numbers::pi * local / sk.gait().stance), 2);
    const std::size_t c = Skeleton::contact_point(now, i);
    weighted += w * -(sk.sole_x(after, i, c) - sk.sole_x(before, i, c)) / (2.0 * h);
    weights += w;
  }
  return {weights > 0.0 ? weighted / weights : 0.0, weights};
}

//! The pelvis's forward travel over a stride, tabulated so that the foot on the ground barely
//! slides: in stance the body moves forward about as fast as the contact point moves backwards
//! relative to the pelvis; in double support the two feet are blended; in flight (jogging) the
//! mean speed takes over.
class ForwardTrack {
 public:
  explicit ForwardTrack(const Skeleton& sk) : table_(kSteps + 1, 0.0) {
    std::array<std::pair<double, double>, kSteps> pull{};
    double mean = 0.0;
    double weight_sum = 0.0;
    for (std::size_t j = 0; j < kSteps; ++j) {
      pull[j] = stance_velocity(sk, static_cast<double>(j) / kSteps, 0.5 / kSteps);
      mean += pull[j].first * pull[j].second;
      weight_sum += pull[j].second;
    }
    mean /= weight_sum;
    std::array<double, kSteps> velocity{};
    for (std::size_t j = 0; j < kSteps; ++j) {
      velocity[j] = pull[j].second > 0.0 ? pull[j].first : mean;  // flight: no foot to follow
    }
    // A circular moving average smooths the switches between heel, toe and the other foot.
    constexpr std::size_t kHalf = kSteps / 25;
    double sum = 0.0;
    for (std::size_t j = kSteps - kHalf; j < kSteps + kHalf + 1; ++j) sum += velocity[j % kSteps];
    for (std::size_t j = 0; j < kSteps; ++j) {
      const double v = mean + kFollowStance * (sum / (2 * kHalf + 1) - mean);
      table_[j + 1] = table_[j] + v / kSteps;
      sum += velocity[(j + kHalf + 1) % kSteps] - velocity[(j + kSteps - kHalf) % kSteps];
    }
  }

  //! Pelvis origin x (metres) after `cycles` strides (any non-negative real).
  [[nodiscard]] double x(double cycles) const {
    const double whole = std::floor(cycles);
    const double at = (cycles - whole) * kSteps;
    const auto j = std::min(static_cast<std::size_t>(at), kSteps - 1);
    const double f = at - static_cast<double>(j);
    return whole * table_[kSteps] + table_[j] + f * (table_[j + 1] - table_[j]);
  }

 private:
  static constexpr std::size_t kSteps = 256;
  //! How much of the stance-foot speed profile the pelvis follows (1: the foot never slides,
  //! but the textbook curves then ask for a pelvis that nearly stops in double support; 0: a
  //! constant speed, and the stance foot slides by ~13 cm). 0.7 keeps both within reason.
  static constexpr double kFollowStance = 0.7;
  std::vector<double> table_;
};

//! Normal deviates from a std::mt19937_64 by Box–Muller (portable: the standard library's
//! normal_distribution differs between implementations, the engine's output does not).
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed) : rng_(seed) {}
  double next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = uniform_open();
    const double u2 = uniform_open();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(kTwoPi * u2);
    has_spare_ = true;
    return r * std::cos(kTwoPi * u2);
  }

 private:
  //! Uniform in (0, 1): 53 random bits, never 0 (log) .
  double uniform_open() { return (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53; }
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

//! Flight-phase lift (jogging): a parabola over each interval where neither foot is down.
double flight_lift(const GaitProfile& g, double phase) {
  if (g.flight_lift_m <= 0.0) return 0.0;
  for (const double start : {g.stance, g.stance + 0.5}) {
    const double s = (wrap(phase - start)) / (0.5 - g.stance);
    if (s < 1.0) return 4.0 * g.flight_lift_m * s * (1.0 - s);
  }
  return 0.0;
}

//! A number for a message: shortest "%g" form ("0.5", "1e+07").
std::string number(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%g", v);
  return buf.data();
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

Vec3 attachment(const BodyPose& b, const MarkerDef& m, double scale) {
  const Vec3 offset = m.offset * scale;
  if (m.segment == Segment::Pelvis) return b.pelvis_origin + b.pelvis * offset;
  const LegPose& l = b.legs[m.side == Side::Left ? 0 : 1];
  switch (m.segment) {
    case Segment::Thigh:
      return l.hip + l.thigh * offset;
    case Segment::Shank:
      return l.knee + l.shank * offset;
    default:
      return l.ankle + l.foot * offset;
  }
}

}  // namespace

SegmentLengths segment_lengths(double height_m) noexcept {
  const double s = height_m / kReferenceHeight;
  return {0.100 * height_m, 0.245 * height_m, 0.246 * height_m, (kToeJoint * s).norm()};
}

double gait_cycle_seconds(Motion motion) noexcept { return profile(motion).cycle_s; }
double stance_fraction(Motion motion) noexcept { return profile(motion).stance; }

JointAngles gait_angles(Motion motion, double phase) noexcept {
  const GaitProfile& g = profile(motion);
  const double p = wrap(phase);
  JointAngles a;
  const double w1 = kTwoPi * p;
  a.hip_flexion = g.hip[0] + g.hip[1] * std::cos(w1) + g.hip[2] * std::sin(w1) +
                  g.hip[3] * std::cos(2.0 * w1) + g.hip[4] * std::sin(2.0 * w1);
  a.hip_adduction = g.adduction_amp * std::cos(kTwoPi * (p - 0.15));
  a.knee_flexion = g.knee_base + bump(p, g.knee_load) + bump(p, g.knee_swing);
  double textbook = 0.0;
  for (const auto& b : g.ankle) textbook += bump(p, b);
  // The sagittal angles add up along the chain: this ankle angle puts the foot level.
  const double level = pelvis_tilt(g, p) - a.hip_flexion + a.knee_flexion;
  const double w = foot_flat_weight(g, p);
  a.ankle_dorsiflexion = (1.0 - w) * textbook + w * level;
  return a;
}

std::string_view to_string(Motion motion) noexcept { return motion == Motion::Jog ? "jog" : "walk"; }

std::optional<Motion> parse_motion(std::string_view name) noexcept {
  if (name == "walk") return Motion::Walk;
  if (name == "jog") return Motion::Jog;
  return std::nullopt;
}

void validate_synth_options(const SynthOptions& o) {
  require(std::isfinite(o.seconds) && o.seconds > 0.0 && o.seconds <= 3600.0,
          "seconds must be in (0, 3600], got " + number(o.seconds));
  require(std::isfinite(o.rate) && o.rate >= 1.0 && o.rate <= 10000.0,
          "rate must be in [1, 10000] Hz, got " + number(o.rate));
  const double frames = std::round(o.seconds * o.rate);
  require(frames >= 1.0 && frames <= 1e7,
          "seconds * rate gives " + number(frames) + " frames; it must be 1 to 10000000");
  require(std::isfinite(o.noise_mm) && o.noise_mm >= 0.0 && o.noise_mm <= 100.0,
          "noise_mm must be in [0, 100], got " + number(o.noise_mm));
  require(std::isfinite(o.height_m) && o.height_m >= 1.0 && o.height_m <= 2.5,
          "height_m must be in [1, 2.5], got " + number(o.height_m));
}

Trial make_synthetic_trial(const SynthOptions& options) {
  validate_synth_options(options);
  const Skeleton skeleton(options.motion, options.height_m);
  const GaitProfile& g = skeleton.gait();
  const auto defs = marker_definitions(options.marker_set);

  // Designated initializers, not assignments: g++ 12 at -O3 warns falsely (-Wrestrict) when a
  // short literal is assigned to a std::string member here.
  Trial trial{.source = "synthetic " + std::string(to_string(options.motion)) + " (" +
                        std::string(to_string(options.marker_set)) + ")",
              .format = "synthetic",
              .labels = {},
              .rate = options.rate,
              .first_frame = 1,
              .frame_count = static_cast<std::size_t>(std::round(options.seconds * options.rate)),
              .units = "m",
              .metres_per_unit = 1.0,
              .markers = {},
              .warnings = {},
              .declared_subjects = {}};
  for (const auto& d : defs) trial.labels.push_back(d.label);
  for (const auto& l : joint_centre_labels()) trial.labels.push_back(l);
  trial.markers.reserve(trial.frame_count * trial.labels.size());

  const ForwardTrack track(skeleton);
  const double sigma = options.noise_mm * 1e-3;
  GaussianNoise noise(options.seed);
  for (std::size_t k = 0; k < trial.frame_count; ++k) {
    const double t = static_cast<double>(k) / options.rate;
    const double phase = wrap(t / g.cycle_s);
    const Vec3 origin(track.x(t / g.cycle_s), -g.sway_m * std::sin(kTwoPi * phase), 0.0);
    BodyPose b = skeleton.pose(phase, origin);
    // Put the lowest sole point on the floor (and lift the body in a flight phase).
    const Vec3 up(0.0, 0.0, flight_lift(g, phase) - skeleton.lowest_sole(b));
    for (const auto& d : defs) {
      Vec3 p = attachment(b, d, skeleton.scale()) + up;
      if (sigma > 0.0) {
        for (int c = 0; c < 3; ++c) p[c] += sigma * noise.next();
      }
      trial.markers.push_back(to_marker(p));
    }
    for (const auto& l : b.legs) {
      for (const Vec3& jc : {l.hip, l.knee, l.ankle, l.toe}) trial.markers.push_back(to_marker(jc + up));
    }
  }
  return trial;
}

}  // namespace legik
