#include "tools/solve_outputs.hpp"

#include <cmath>
#include <cstdint>
#include <iterator>

#include <fmt/compile.h>
#include <fmt/format.h>

namespace legik::cli {
namespace {

using Buffer = fmt::memory_buffer;

//! A coordinate or length in metres with six decimals (to the µm), or an empty cell when it does
//! not exist. These cells are most of delta.csv and distances.csv (about 0.5 M per 10,000 frames):
//! they are written as an integer count of µm (fmt's general {:.6f} cost ~1,100 instructions per
//! cell), the same text as "{:.6f}".
void put_metres(Buffer& out, double v) {
  out.push_back(',');
  if (!std::isfinite(v)) return;
  const double scaled = std::abs(v) * 1e6;
  // Near a half µm the product's rounding could pick the other neighbour than the exact decimal
  // expansion does: those (and huge values) take the general path, so the text is always {:.6f}'s.
  const double frac = scaled - std::floor(scaled);
  if (!(scaled < 1e15) || std::abs(frac - 0.5) <= scaled * 4e-16 + 1e-9) {
    fmt::format_to(std::back_inserter(out), FMT_COMPILE("{:.6f}"), v);
    return;
  }
  const auto micro = static_cast<std::uint64_t>(std::llround(scaled));
  if (std::signbit(v)) out.push_back('-');
  fmt::format_to(std::back_inserter(out), FMT_COMPILE("{}.{:06}"), micro / 1000000, micro % 1000000);
}

void put_vec(Buffer& out, const Vec3& v) {
  for (int i = 0; i < 3; ++i) put_metres(out, all_finite(v) ? v[i] : NAN);
}

void put_frame_prefix(Buffer& out, const SolvedTrial& run, std::size_t f) {
  const double t = run.rate > 0.0 ? static_cast<double>(f) / run.rate : NAN;
  fmt::format_to(std::back_inserter(out), FMT_COMPILE("{},{:.6f},{}"), f, t, f >= run.first_evaluated_frame ? 1 : 0);
}

std::string segment_name(std::size_t leg, const LegLayout& layout, std::size_t j) {
  return std::string(kLegNames[leg]) + "." + layout.joint_names[j] + "-" + layout.joint_names[j + 1];
}

void put_stats_row(Buffer& out, std::string_view kind, std::string_view name, std::string_view marker,
                   std::string_view quantity, std::string_view unit, const ErrorStats& s) {
  fmt::format_to(std::back_inserter(out), "{},{},{},{},{},{}", kind, name, marker, quantity, unit, s.count);
  for (double v : {s.min, s.max, s.mean, s.median, s.std, s.var, s.rmse, s.p95, s.p99}) {
    fmt::format_to(std::back_inserter(out), ",{:.9g}", v);
  }
  out.push_back('\n');
}

void put_value_row(Buffer& out, std::string_view kind, std::string_view name, std::string_view quantity,
                   std::string_view unit, double value) {
  fmt::format_to(std::back_inserter(out), "{},{},,{},{},1,,{:.9g},,,,,,,\n", kind, name, quantity, unit, value);
}

void put_count_row(Buffer& out, std::string_view name, std::size_t count) {
  fmt::format_to(std::back_inserter(out), "frames,{},,count,frames,{},,,,,,,,,\n", name, count);
}

nlohmann::json stats_json(const ErrorStats& s) {
  return {{"count", s.count}, {"min", s.min},   {"max", s.max},   {"mean", s.mean},
          {"median", s.median}, {"std", s.std}, {"var", s.var},   {"rmse", s.rmse},
          {"p50", s.median},  {"p95", s.p95},   {"p99", s.p99}};
}

}  // namespace

std::size_t frames_solved(const SolvedTrial& run) {
  std::size_t n = 0;
  for (std::size_t f = run.first_evaluated_frame; f < run.frames.size(); ++f) {
    bool ok = true;
    for (const auto& leg : run.frames[f].legs) ok = ok && leg.status != SolveStatus::InvalidInput;
    n += ok ? 1 : 0;
  }
  return n;
}

std::string distances_csv(const SolvedTrial& run) {
  Buffer out;
  fmt::format_to(std::back_inserter(out), "frame,time_s,evaluated");
  for (std::size_t leg = 0; leg < 2; ++leg) {
    const LegLayout& layout = run.layouts[leg];
    for (std::size_t j = 0; j + 1 < layout.joint_names.size(); ++j) {
      fmt::format_to(std::back_inserter(out), ",{}", segment_name(leg, layout, j));
    }
  }
  out.push_back('\n');
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    put_frame_prefix(out, run, f);
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const LegResult& r = run.frames[f].legs[leg];
      const bool solved = r.status != SolveStatus::InvalidInput;
      for (std::size_t j = 0; j + 1 < run.layouts[leg].joint_names.size(); ++j) {
        put_metres(out, solved && j + 1 < r.joint_count ? (r.joints[j + 1] - r.joints[j]).norm() : NAN);
      }
    }
    out.push_back('\n');
  }
  return fmt::to_string(out);
}

std::string delta_csv(const SolvedTrial& run) {
  Buffer out;
  fmt::format_to(std::back_inserter(out),
                 "frame,time_s,evaluated,joint,marker,measured_x,measured_y,measured_z,solved_x,solved_y,"
                 "solved_z,delta_x,delta_y,delta_z,delta_m\n");
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const LegLayout& layout = run.layouts[leg];
      const LegResult& r = run.frames[f].legs[leg];
      const bool solved = r.status != SolveStatus::InvalidInput;
      for (std::size_t p = 0; p < layout.point_names.size(); ++p) {
        const Vec3 nan = Vec3::Constant(NAN);
        const Vec3 measured = p < r.point_count ? r.measured[p] : nan;
        const Vec3 solved_p = solved && p < r.point_count ? r.estimated[p] : nan;
        put_frame_prefix(out, run, f);
        fmt::format_to(std::back_inserter(out), ",{}.{},{}", kLegNames[leg], layout.point_names[p],
                       layout.point_markers[p]);
        put_vec(out, measured);
        put_vec(out, solved_p);
        const Vec3 d = solved_p - measured;
        put_vec(out, d);
        put_metres(out, all_finite(d) ? d.norm() : NAN);
        out.push_back('\n');
      }
    }
  }
  return fmt::to_string(out);
}

std::string summary_csv(const SolvedTrial& run) {
  const TrialMetrics& m = run.metrics;
  Buffer out;
  fmt::format_to(std::back_inserter(out), "kind,name,marker,quantity,unit,count,min,max,mean,median,std,var,rmse,p95,p99\n");
  for (const PointMetrics& p : m.points) {
    put_stats_row(out, "point", p.name, p.marker, "magnitude", "m", p.magnitude);
    put_stats_row(out, "point", p.name, p.marker, "abs_x", "m", p.abs_x);
    put_stats_row(out, "point", p.name, p.marker, "abs_y", "m", p.abs_y);
    put_stats_row(out, "point", p.name, p.marker, "abs_z", "m", p.abs_z);
  }
  for (const SegmentMetrics& s : m.segments) {
    put_value_row(out, "segment", s.name, "calibrated_length", "m", s.calibrated_length);
    put_value_row(out, "segment", s.name, "abs_deviation", "m", s.max_abs_deviation);
  }
  put_stats_row(out, "solve", "leg", "", "iterations", "count", m.iterations);
  put_stats_row(out, "solve", "leg", "", "leg_solve_us", "us", m.leg_solve_us);
  put_stats_row(out, "solve", "frame", "", "frame_solve_us", "us", m.frame_solve_us);
  put_count_row(out, "total", run.frame_count);
  put_count_row(out, "evaluated", m.frames_evaluated);
  put_count_row(out, "solved", frames_solved(run));
  return fmt::to_string(out);
}

nlohmann::json summary_json(const SolvedTrial& run) {
  const TrialMetrics& m = run.metrics;
  nlohmann::json joints = nlohmann::json::object();
  for (const PointMetrics& p : m.points) {
    joints[p.name] = {{"marker", p.marker},
                      {"magnitude_m", stats_json(p.magnitude)},
                      {"abs_x_m", stats_json(p.abs_x)},
                      {"abs_y_m", stats_json(p.abs_y)},
                      {"abs_z_m", stats_json(p.abs_z)}};
  }
  nlohmann::json segments = nlohmann::json::object();
  double dev_max = 0.0;
  for (const SegmentMetrics& s : m.segments) {
    segments[s.name] = {{"calibrated_length_m", s.calibrated_length}, {"max_abs_deviation_m", s.max_abs_deviation}};
    dev_max = std::max(dev_max, s.max_abs_deviation);
  }
  return {{"file", run.source},
          {"subject", run.subject},
          {"markerset", run.markerset},
          {"markerset_note", run.markerset_note},
          {"model", run.model},
          {"model_note", run.model_note},
          {"calibration_note", run.calibration_note},
          {"variant", run.variant},
          {"algorithm", run.algorithm},
          {"frames_total", run.frame_count},
          {"first_evaluated_frame", m.first_evaluated_frame},
          {"frames_evaluated", m.frames_evaluated},
          {"frames_solved", frames_solved(run)},
          {"legs", {{"solves", m.leg_solves}, {"converged", m.legs_converged}, {"degraded", m.legs_degraded},
                    {"invalid", m.legs_invalid}}},
          {"joints", joints},
          {"segments", segments},
          {"segment_dev_max_m", dev_max},
          {"iterations", stats_json(m.iterations)},
          {"leg_solve_us", stats_json(m.leg_solve_us)},
          {"solve_us", stats_json(m.frame_solve_us)}};
}

}  // namespace legik::cli
