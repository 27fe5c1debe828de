#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/metrics.hpp"

namespace legik::cli {

//! One model × variant × algorithm on one file.
struct BenchResult {
  std::string file;
  std::string model;
  std::string variant;  //!< "-" for the tracked model (no thesis variants)
  std::string algorithm;
  TrialMetrics metrics;
  std::size_t frames_solved = 0;
  std::size_t frames_total = 0;
  std::string error;  //!< non-empty: the run failed (and has no metrics)
  std::string subject;            //!< the person (protocol/subjects.hpp); "" unnamed
  std::size_t file_subjects = 1;  //!< subjects in the file: the table names them when > 1
};

//! The leaderboard: one Markdown table, rows ranked by knee mean error within each file and
//! subject ("file (subject)" when a file holds several people; ties
//! and failures keep the run order); knee/heel mean, p95, max (cm), max segment deviation (µm),
//! per-frame solve time p50/p99 (µs, both legs), iterations p50/p99, frames solved/total.
[[nodiscard]] std::string bench_markdown(const std::vector<BenchResult>& results);

//! {"results": [{file, subject, model, variant, algorithm, joints: {LABEL: {mean_m, p95_m, max_m, rmse_m}},
//! segment_dev_max_m, solve_us: {p50, p99}, iterations: {p50, p99}, frames_solved,
//! frames_evaluated, frames_total}]} in run order; failed runs are left out.
[[nodiscard]] nlohmann::json bench_json(const std::vector<BenchResult>& results);

}  // namespace legik::cli
