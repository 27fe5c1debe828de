#include "tools/bench_table.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <numeric>

#include <fmt/format.h>

namespace legik::cli {
namespace {

//! The compared point that stands for the knee: the knee marker ("knee" in the thesis model,
//! "knee_marker" in the tracked model, whose "knee" is an unmeasured joint centre).
std::string knee_point(const TrialMetrics& m) {
  return std::isnan(m.mean_error("knee")) ? "knee_marker" : "knee";
}

//! The compared point of the heel column: the heel, or the ankle of the heel-less chain.
std::string heel_point(const TrialMetrics& m) { return std::isnan(m.mean_error("heel")) ? "ankle" : "heel"; }

std::string cm(double metres) { return std::isfinite(metres) ? fmt::format("{:.2f}", 100 * metres) : "-"; }

std::string triple(const TrialMetrics& m, const std::string& point) {
  return cm(m.mean_error(point)) + " / " + cm(m.p95_error(point)) + " / " + cm(m.max_error(point));
}

//! The heel column's cell; the heel-less chain's ankle is marked as such.
std::string heel_cell(const TrialMetrics& m) {
  const std::string point = heel_point(m);
  return (point == "ankle" && !std::isnan(m.mean_error(point)) ? "ankle " : "") + triple(m, point);
}

double sort_key(const BenchResult& r) {
  if (!r.error.empty()) return INFINITY;
  const double v = r.metrics.mean_error(knee_point(r.metrics));
  return std::isnan(v) ? INFINITY : v;
}

//! Micrometres, 0.1 µm resolution; below that one significant digit: solvers that keep lengths
//! exact show rounding noise (about 1e-9 µm), i.e. the column is measured, not zero by construction.
std::string um(double metres) {
  if (!std::isfinite(metres)) return "inf";
  const double v = 1e6 * metres;
  return v >= 0.1 ? fmt::format("{:.1f}", v) : fmt::format("{:.1g}", v);
}

std::string label_of(const PointMetrics& p) { return p.marker.empty() ? p.name : p.marker; }

}  // namespace

std::string bench_markdown(const std::vector<BenchResult>& results) {
  std::vector<std::size_t> order(results.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (results[a].file != results[b].file || results[a].subject != results[b].subject) {
      return a < b;  // files and subjects keep their order
    }
    return sort_key(results[a]) < sort_key(results[b]);
  });
  fmt::memory_buffer out;
  auto o = std::back_inserter(out);
  fmt::format_to(o, "| file | model | variant | algorithm | knee mean / p95 / max (cm) | heel mean / p95 / max (cm) "
                    "| max segment dev (µm) | solve p50 / p99 (µs/frame) | iterations p50 / p99 | frames solved / total |\n"
                    "|---|---|---|---|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t i : order) {
    const BenchResult& r = results[i];
    std::string file = std::filesystem::path(r.file).filename().string();
    if (r.file_subjects > 1) file += " (" + (r.subject.empty() ? std::string("unnamed") : r.subject) + ")";
    if (!r.error.empty()) {
      fmt::format_to(o, "| {} | {} | {} | {} | failed: {} | | | | | |\n", file, r.model, r.variant, r.algorithm, r.error);
      continue;
    }
    const TrialMetrics& m = r.metrics;
    fmt::format_to(o, "| {} | {} | {} | {} | {} | {} | {} | {:.2f} / {:.2f} | {:g} / {:g} | {} / {} |\n", file,
                   r.model, r.variant, r.algorithm, triple(m, knee_point(m)), heel_cell(m),
                   um(m.max_segment_deviation()), m.frame_solve_us.median, m.frame_solve_us.p99,
                   m.iterations.median, m.iterations.p99, r.frames_solved, r.frames_total);
  }
  return fmt::to_string(out);
}

nlohmann::json bench_json(const std::vector<BenchResult>& results) {
  nlohmann::json list = nlohmann::json::array();
  for (const BenchResult& r : results) {
    if (!r.error.empty()) continue;
    const TrialMetrics& m = r.metrics;
    nlohmann::json joints = nlohmann::json::object();
    for (const PointMetrics& p : m.points) {
      if (p.magnitude.count == 0) continue;
      joints[label_of(p)] = {{"mean_m", p.magnitude.mean}, {"p95_m", p.magnitude.p95}, {"max_m", p.magnitude.max},
                             {"rmse_m", p.magnitude.rmse}};
    }
    list.push_back({{"file", r.file},
                    {"subject", r.subject},
                    {"model", r.model},
                    {"variant", r.variant},
                    {"algorithm", r.algorithm},
                    {"joints", joints},
                    {"segment_dev_max_m", m.max_segment_deviation()},
                    {"solve_us", {{"p50", m.frame_solve_us.median}, {"p99", m.frame_solve_us.p99}}},
                    {"iterations", {{"p50", m.iterations.median}, {"p99", m.iterations.p99}}},
                    {"frames_solved", r.frames_solved},
                    {"frames_evaluated", m.frames_evaluated},
                    {"frames_total", r.frames_total}});
  }
  return {{"results", list}};
}

}  // namespace legik::cli
