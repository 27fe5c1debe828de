// Solve time and iterations of every model × variant × algorithm on real trials, built exactly as
// `legik bench` builds them (its defaults through config/leg_setup's make_leg_setup, then the leg
// models' run_trial, as tools/run_setup and tools/solve_pipeline do), one run at a time on one
// thread: per frame (both legs) p50 / p99 / max of the whole per-frame call and of the two leg IK
// solves alone, per leg solve the iteration p50 / p99 / max, the fraction of leg solves that hit
// the iteration cap and an iteration histogram. Prints a Markdown table.
//
//   bench_real_trials [--repeat N] [--model M] [--variant V] [--algorithm A] FILES...
//
// Every frame of the trial is timed (the calibration window too: legikd solves it as well); the
// time of a frame is its minimum over the repeats.
#include <algorithm>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "config/chain_config.hpp"
#include "config/leg_setup.hpp"
#include "protocol/trial.hpp"
#include "tests/bench/percentile.hpp"
#include "solver/trial_runner.hpp"

namespace legik::bench {
namespace {

// Iteration histogram bins: 0, 1, 2, 3, 4-5, 6-10, 11-20, 21 to the cap (exclusive), the cap.
constexpr std::array<int, 8> kBinUpper{0, 1, 2, 3, 5, 10, 20, 1 << 30};

std::string histogram(const std::vector<int>& iterations, int cap) {
  std::array<std::size_t, 9> count{};
  for (int it : iterations) {
    if (it >= cap) {
      ++count[8];
      continue;
    }
    std::size_t b = 0;
    while (it > kBinUpper[b]) ++b;
    ++count[b];
  }
  std::string out;
  for (std::size_t b = 0; b < count.size(); ++b) out += fmt::format("{}{}", b ? " " : "", count[b]);
  return out;
}

struct Row {
  std::string file, model, variant, algorithm, error;
  std::vector<double> frame_us, legs_us;
  std::vector<int> iterations;
};

Row run_one(const Trial& trial, const ChainConfig& config, int repeat) {
  Row row{trial.source, config.model, config.model == "tracked" ? "-" : config.variant,
          config.algorithm, {}, {}, {}, {}};
  try {
    const std::array<ChainOrigin, 2> origins{};
    const auto setup = make_leg_setup(config, trial, nullptr, origins);
    if (!setup) throw std::runtime_error("no marker set");
    TrialRunOptions options = setup->options;
    options.keep_frames = true;
    // Every repeat solves the same frames with the same state (each run starts afresh), so the
    // work per frame is identical: the per-frame minimum over the repeats drops the time the
    // thread spent preempted by other processes on a loaded machine.
    TrialRun run = run_trial(trial, setup->model, options);
    for (int r = 1; r < repeat; ++r) keep_fastest(run.frames, run_trial(trial, setup->model, options).frames);
    for (const FrameResult& f : run.frames) {
      if (f.legs[0].status == SolveStatus::InvalidInput || f.legs[1].status == SolveStatus::InvalidInput) continue;
      row.frame_us.push_back(f.solve_us);
      row.legs_us.push_back(f.legs[0].solve_us + f.legs[1].solve_us);
      for (const LegResult& l : f.legs) row.iterations.push_back(l.iterations);
    }
  } catch (const std::exception& e) {
    row.error = e.what();
  }
  return row;
}

std::vector<std::string> applicable_models(const ChainConfig& base, const Trial& trial) {
  std::vector<std::string> out;
  ChainConfig thesis = base;
  thesis.model = "thesis";
  if (detection_failure(thesis, trial).empty()) out.emplace_back("thesis");
  ChainConfig tracked = base;
  tracked.model = "tracked";
  if (detection_failure(tracked, trial).empty()) out.emplace_back("tracked");
  return out;
}

std::string short_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace
}  // namespace legik::bench

int main(int argc, char** argv) {
  using namespace legik;
  CLI::App app{"solve time and iterations per model x variant x algorithm on real trials"};
  std::vector<std::string> files;
  int repeat = 3;
  app.add_option("FILES", files, "trials (C3D or TRC)")->required()->check(CLI::ExistingFile);
  app.add_option("--repeat", repeat, "solve each trial this many times (default 3)")->check(CLI::Range(1, 100));
  std::string only_model, only_variant, only_algorithm;
  app.add_option("--model", only_model, "only this model (thesis | tracked; default: every one that applies)");
  app.add_option("--variant", only_variant, "only this thesis variant (default: every one)");
  app.add_option("--algorithm", only_algorithm, "only this algorithm (default: every one)");
  CLI11_PARSE(app, argc, argv);

  const ChainConfig base{};  // legik bench's defaults (no --config, no chain options)
  const int cap = base.solver.max_iterations;
  std::printf(
      "| file | model | variant | algorithm | frame µs p50 / p99 / max | both legs' IK µs p50 / p99 / max "
      "| iterations p50 / p99 / max | cap hit (%% of leg solves) | iterations 0/1/2/3/4-5/6-10/11-20/21-%d/%d |\n",
      cap - 1, cap);
  std::printf("|---|---|---|---|---:|---:|---:|---:|---|\n");
  for (const auto& file : files) {
    Trial trial;
    try {
      trial = load_trial(file);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", file.c_str(), e.what());
      continue;
    }
    for (const auto& model : bench::applicable_models(base, trial)) {
      if (!only_model.empty() && model != only_model) continue;
      // Model and variant are set for every row: the defaults are "auto" (resolve_model), which
      // would pick the model and variant from the labels. The tracked model has no variants.
      const std::vector<std::string_view> variants =
          model == "tracked" ? std::vector<std::string_view>{"unconstrained"} : variant_names();
      for (const auto variant : variants) {
        if (variant == "auto") continue;  // a name for one of the others (resolve_model)
        if (!only_variant.empty() && model != "tracked" && variant != only_variant) continue;
        for (const auto algorithm : algorithm_names()) {
          if (!only_algorithm.empty() && algorithm != only_algorithm) continue;
          ChainConfig config = base;
          config.model = model;
          config.variant = std::string(variant);
          config.algorithm = std::string(algorithm);
          const bench::Row r = bench::run_one(trial, config, repeat);
          const std::string name = bench::short_name(r.file);
          if (!r.error.empty() || r.frame_us.empty()) {
            std::printf("| %s | %s | %s | %s | failed: %s | | | | |\n", name.c_str(), r.model.c_str(),
                        r.variant.c_str(), r.algorithm.c_str(), r.error.empty() ? "no frame solved" : r.error.c_str());
            std::fflush(stdout);
            continue;
          }
          std::vector<double> iters(r.iterations.begin(), r.iterations.end());
          const auto hits = std::count_if(r.iterations.begin(), r.iterations.end(), [cap](int i) { return i >= cap; });
          std::printf("| %s | %s | %s | %s | %.2f / %.2f / %.1f | %.2f / %.2f / %.1f | %.0f / %.0f / %.0f | %.2f | %s |\n",
                      name.c_str(), r.model.c_str(), r.variant.c_str(), r.algorithm.c_str(),
                      bench::percentile(r.frame_us, 0.5), bench::percentile(r.frame_us, 0.99),
                      bench::percentile(r.frame_us, 1.0), bench::percentile(r.legs_us, 0.5),
                      bench::percentile(r.legs_us, 0.99), bench::percentile(r.legs_us, 1.0),
                      bench::percentile(iters, 0.5), bench::percentile(iters, 0.99),
                      bench::percentile(iters, 1.0),
                      100.0 * static_cast<double>(hits) / static_cast<double>(r.iterations.size()),
                      bench::histogram(r.iterations, cap).c_str());
          std::fflush(stdout);
        }
      }
    }
  }
  return 0;
}
