// Cost of several people in one stream (issue 16): each real trial given is put N times into one
// recording (combine_subjects: copies 2 m apart, copy k shifted by k frames so their gait phases
// differ) and solved frame by frame by legikd's SubjectSolver, built as legikd builds it (--model
// auto per subject, calibrated from the recording, each leg solve's deadline from budget_us).
// Per N: the share of leg solves with their inputs, per-frame solve p50 / p99 / max, p50 per
// subject, and frames over budget_us.
//
//   bench_subjects [--counts 1,2,4,8] [--repeat 3] [--budget-us 1000] FILES...
//
// The time of a frame is its minimum over the repeats (each repeat resets the warm starts).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "protocol/subjects.hpp"
#include "protocol/trial.hpp"
#include "tests/bench/percentile.hpp"
#include "server/leg_solver_setup.hpp"
#include "server/subject_solver.hpp"

namespace legik::bench {
namespace {

struct Row {
  std::string file;
  std::size_t subjects = 0;
  std::size_t frames = 0;
  double p50 = 0.0, p99 = 0.0, max = 0.0;
  std::size_t over = 0;
  double solved = 0.0;  //!< fraction of chain solves with inputs (the rest: markers missing)
};

Row run(const std::string& path, const Trial& trial, std::size_t n, int repeat, double budget_us) {
  std::vector<std::string> names;
  std::vector<SubjectPart> parts;
  names.reserve(n);
  for (std::size_t k = 0; k < n; ++k) names.push_back(fmt::format("P{}", k + 1));
  for (std::size_t k = 0; k < n; ++k) {
    parts.push_back({&trial, names[k], {2.0 * static_cast<double>(k), 0.0, 0.0}, k});
  }
  const Trial combined = combine_subjects(parts);
  ChainConfig config;
  config.solver.deadline_us = server::leg_solve_deadline_us(budget_us);
  server::SubjectSolver solver(combined, server::leg_solver_factory(config, nullptr));
  std::vector<server::ChainFrame> out(solver.chains().size());
  for (std::size_t c = 0; c < out.size(); ++c) out[c].joint_count = solver.chains()[c].joints.size();
  std::vector<double> best(combined.frame_count, 1e300);
  std::size_t solves = 0;
  std::size_t solved = 0;
  for (int r = 0; r < repeat; ++r) {
    solver.reset();
    for (std::size_t f = 0; f < combined.frame_count; ++f) {
      const auto t0 = std::chrono::steady_clock::now();
      solver.solve(combined.frame(f), out);
      const auto t1 = std::chrono::steady_clock::now();
      best[f] = std::min(best[f], std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r == 0 && f + 1 >= n && f < trial.frame_count) {
        for (const server::ChainFrame& c : out) {
          ++solves;
          if (c.status != SolveStatus::InvalidInput) ++solved;
        }
      }
    }
  }
  // Frames where every subject is in (the shifted copies' overlap).
  const std::vector<double> all(best.begin() + static_cast<std::ptrdiff_t>(n - 1),
                                best.begin() + static_cast<std::ptrdiff_t>(trial.frame_count));
  Row row{path, n, all.size(), percentile(all, 0.5), percentile(all, 0.99), *std::max_element(all.begin(), all.end()), 0};
  row.solved = solves > 0 ? static_cast<double>(solved) / static_cast<double>(solves) : 0.0;
  row.over = static_cast<std::size_t>(std::count_if(all.begin(), all.end(), [&](double t) { return t > budget_us; }));
  return row;
}

}  // namespace
}  // namespace legik::bench

int main(int argc, char** argv) {
  using namespace legik;
  CLI::App app{"bench_subjects: per-frame solve cost of 1..N subjects in one stream, on real trials"};
  std::vector<std::size_t> counts{1, 2, 4, 8};
  int repeat = 3;
  double budget_us = 1000.0;
  std::vector<std::string> files;
  app.add_option("--counts", counts, "subject counts")->delimiter(',');
  app.add_option("--repeat", repeat, "passes per count (each frame's minimum is kept)")->check(CLI::PositiveNumber);
  app.add_option("--budget-us", budget_us, "legikd's budget_us (leg deadlines from it; frames over it counted)");
  app.add_option("files", files, "real trials (C3D/TRC)")->required();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);
  std::printf("| trial | subjects | frames | legs solved | p50 µs | p99 µs | max µs | p50 per subject µs | over %g µs |\n",
              budget_us);
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& f : files) {
    try {
      const Trial trial = load_trial(f);
      for (const std::size_t n : counts) {
        if (n == 0 || n >= trial.frame_count) continue;
        const auto r = bench::run(f, trial, n, repeat, budget_us);
        std::printf("| %s | %zu | %zu | %.0f %% | %.1f | %.1f | %.1f | %.2f | %zu |\n", r.file.c_str(), r.subjects,
                    r.frames, 100.0 * r.solved, r.p50, r.p99, r.max, r.p50 / static_cast<double>(r.subjects), r.over);
        std::fflush(stdout);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_subjects: %s: %s\n", f.c_str(), e.what());
      return 1;
    }
  }
  return 0;
}
