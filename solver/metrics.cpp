#include "solver/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "solver/marker_sets.hpp"

namespace legik {
namespace {

double percentile_sorted(std::span<const double> sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double t = pos - static_cast<double>(lo);
  return sorted[lo] + t * (sorted[hi] - sorted[lo]);
}

bool ends_with_point(const std::string& name, const std::string& point) {
  const std::string suffix = "." + point;
  return name.size() >= suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

//! The largest `field` of the magnitude stats of the points named "*.<point>"; NaN if none.
double largest(const std::vector<PointMetrics>& points, const std::string& point,
               double ErrorStats::*field) noexcept {
  double m = std::nan("");
  for (const PointMetrics& p : points) {
    if (ends_with_point(p.name, point) && p.magnitude.count > 0) {
      m = std::isnan(m) ? p.magnitude.*field : std::max(m, p.magnitude.*field);
    }
  }
  return m;
}

struct PointSamples {
  std::vector<double> magnitude, x, y, z;
};

}  // namespace

ErrorStats compute_stats(std::span<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  double sum_sq = 0.0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
  }
  const auto n = static_cast<double>(values.size());
  s.min = values.front();
  s.max = values.back();
  s.mean = sum / n;
  double dev_sq = 0.0;
  for (double v : values) dev_sq += (v - s.mean) * (v - s.mean);
  s.var = dev_sq / n;
  s.std = std::sqrt(s.var);
  s.rmse = std::sqrt(sum_sq / n);
  s.median = percentile_sorted(values, 0.5);
  s.p95 = percentile_sorted(values, 0.95);
  s.p99 = percentile_sorted(values, 0.99);
  return s;
}

const PointMetrics* TrialMetrics::point(const std::string& name) const noexcept {
  for (const PointMetrics& p : points) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

double TrialMetrics::mean_error(const std::string& point_name) const noexcept {
  double sum = 0.0;
  int n = 0;
  for (const PointMetrics& p : points) {
    if (ends_with_point(p.name, point_name) && p.magnitude.count > 0) {
      sum += p.magnitude.mean;
      ++n;
    }
  }
  return n > 0 ? sum / n : std::nan("");
}

double TrialMetrics::max_error(const std::string& point_name) const noexcept {
  return largest(points, point_name, &ErrorStats::max);
}

double TrialMetrics::p95_error(const std::string& point_name) const noexcept {
  return largest(points, point_name, &ErrorStats::p95);
}

double TrialMetrics::max_segment_deviation() const noexcept {
  double m = 0.0;
  for (const SegmentMetrics& s : segments) m = std::max(m, s.max_abs_deviation);
  return m;
}

double TrialMetrics::max_model_length_change() const noexcept {
  double m = 0.0;
  for (const SegmentMetrics& s : segments) {
    m = std::max({m, s.calibrated_length - s.min_model_length, s.max_model_length - s.calibrated_length});
  }
  return m;
}

TrialMetrics compute_trial_metrics(const std::array<LegLayout, 2>& layouts,
                                   std::span<const FrameResult> frames,
                                   std::size_t first_evaluated_frame) {
  TrialMetrics m;
  m.first_evaluated_frame = std::min(first_evaluated_frame, frames.size());
  m.frames_evaluated = frames.size() - m.first_evaluated_frame;
  std::array<std::vector<PointSamples>, 2> samples;
  std::vector<double> iterations, leg_us, frame_us;
  for (LegSide side : kLegSides) {
    const LegLayout& layout = layouts[leg_index(side)];
    samples[leg_index(side)].resize(layout.point_names.size());
    for (std::size_t j = 0; j + 1 < layout.joint_names.size(); ++j) {
      m.segments.push_back({std::string(to_string(side)) + "." + layout.joint_names[j] + "-" +
                                layout.joint_names[j + 1],
                            layout.segment_lengths.at(j), 0.0, layout.segment_lengths.at(j),
                            layout.segment_lengths.at(j)});
    }
  }
  for (std::size_t f = m.first_evaluated_frame; f < frames.size(); ++f) {
    frame_us.push_back(frames[f].solve_us);
    std::size_t segment = 0;
    for (LegSide side : kLegSides) {
      const LegResult& leg = frames[f].legs[leg_index(side)];
      const LegLayout& layout = layouts[leg_index(side)];
      ++m.leg_solves;
      if (leg.status == SolveStatus::InvalidInput) {
        ++m.legs_invalid;
        segment += layout.segment_lengths.size();
        continue;
      }
      ++(leg.status == SolveStatus::Converged ? m.legs_converged : m.legs_degraded);
      iterations.push_back(leg.iterations);
      leg_us.push_back(leg.solve_us);
      for (std::size_t j = 0; j + 1 < leg.joint_count && j < layout.segment_lengths.size(); ++j) {
        const double model = j < leg.length_count ? leg.lengths[j] : layout.segment_lengths[j];
        const double dev = std::abs((leg.joints[j + 1] - leg.joints[j]).norm() - model);
        SegmentMetrics& s = m.segments[segment + j];
        s.max_abs_deviation = std::max(s.max_abs_deviation, std::isfinite(dev) ? dev : INFINITY);
        s.min_model_length = std::min(s.min_model_length, model);
        s.max_model_length = std::max(s.max_model_length, model);
      }
      segment += layout.segment_lengths.size();
      for (std::size_t p = 0; p < leg.point_count && p < layout.point_names.size(); ++p) {
        if (!all_finite(leg.measured[p]) || !all_finite(leg.estimated[p])) continue;
        const Vec3 d = leg.estimated[p] - leg.measured[p];
        PointSamples& ps = samples[leg_index(side)][p];
        ps.magnitude.push_back(d.norm());
        ps.x.push_back(std::abs(d.x()));
        ps.y.push_back(std::abs(d.y()));
        ps.z.push_back(std::abs(d.z()));
      }
    }
  }
  for (LegSide side : kLegSides) {
    const LegLayout& layout = layouts[leg_index(side)];
    for (std::size_t p = 0; p < layout.point_names.size(); ++p) {
      PointSamples& ps = samples[leg_index(side)][p];
      m.points.push_back({std::string(to_string(side)) + "." + layout.point_names[p],
                          p < layout.point_markers.size() ? layout.point_markers[p] : "",
                          compute_stats(ps.magnitude), compute_stats(ps.x), compute_stats(ps.y),
                          compute_stats(ps.z)});
    }
  }
  m.iterations = compute_stats(iterations);
  m.leg_solve_us = compute_stats(leg_us);
  m.frame_solve_us = compute_stats(frame_us);
  return m;
}

}  // namespace legik
