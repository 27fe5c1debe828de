#pragma once

// The text outputs of `legik solve` (the thesis's result folder, with the summary it lacked).
// Metres throughout, 6 decimals (micrometres); a value that does not exist is an empty cell.

#include <string>

#include <nlohmann/json.hpp>

#include "tools/solved_trial.hpp"

namespace legik::cli {

//! distances.csv: one row per frame; one column per segment of each leg ("left.LASI-LKNE"):
//! the distance between consecutive solved joints. Header:
//! frame,time_s,evaluated,<side>.<joint>-<joint>...
[[nodiscard]] std::string distances_csv(const SolvedTrial& run);

//! delta.csv: one row per frame and compared point. Header:
//! frame,time_s,evaluated,joint,marker,measured_x,measured_y,measured_z,solved_x,solved_y,
//! solved_z,delta_x,delta_y,delta_z,delta_m  (delta = solved - measured)
[[nodiscard]] std::string delta_csv(const SolvedTrial& run);

//! summary.csv: one row per statistic set. Header:
//! kind,name,marker,quantity,unit,count,min,max,mean,median,std,var,rmse,p95,p99
//! kinds: point (quantities magnitude, abs_x, abs_y, abs_z; metres), segment (calibrated_length
//! and abs_deviation: one value, in `max`), solve (iterations; leg_solve_us and frame_solve_us in
//! µs), frames (total, evaluated, solved: the number in `count`).
[[nodiscard]] std::string summary_csv(const SolvedTrial& run);

//! summary.json: the same figures as an object (see docs/cli.md).
[[nodiscard]] nlohmann::json summary_json(const SolvedTrial& run);

}  // namespace legik::cli
