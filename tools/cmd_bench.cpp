// `legik bench FILES...`: every model × variant × algorithm on every file, as a leaderboard.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>

#include <fmt/format.h>

#include "protocol/subjects.hpp"
#include "solver/leg_model.hpp"
#include "solver/marker_sets.hpp"
#include "solver/solver.hpp"
#include "solver/trial_runner.hpp"
#include "tools/bench_table.hpp"
#include "tools/chain_options.hpp"
#include "tools/commands.hpp"
#include "tools/run_setup.hpp"
#include "tools/solve_pipeline.hpp"

namespace legik::cli {
namespace {

struct BenchArgs {
  std::vector<std::string> files;
  std::vector<std::string> models;
  std::vector<std::string> algorithms;
  std::vector<std::string> variants;
  bool json = false;
  unsigned jobs = 0;  //!< 0: one per core
  unsigned repeat = 1;  //!< solves per run; each frame's time is its minimum over them
  ChainOptions chain;
};

struct Job {
  std::size_t file = 0;  //!< index into the bench trials (one per subject of each file)
  ChainConfig config;
  unsigned repeat = 1;
};

//! One subject of one input file: what the jobs run on.
struct BenchTrial {
  Trial trial;
  std::string subject;
  std::size_t file_subjects = 1;
};

//! Every subject of every file: a file of one subject as it is, several people each on their own
//! points (labels without the prefix).
std::vector<BenchTrial> load_bench_trials(const std::vector<std::string>& files) {
  std::vector<BenchTrial> out;
  for (const auto& f : files) {
    Trial t = load_trial(f);
    const std::vector<Subject> subjects = find_subjects(t);
    if (subjects.size() <= 1) {
      std::string name = subjects.empty() ? std::string{} : subjects.front().name;
      out.push_back({std::move(t), std::move(name), 1});
      continue;
    }
    for (const Subject& s : subjects) out.push_back({subject_trial(t, s), s.name, subjects.size()});
  }
  return out;
}

std::vector<std::string> names(const std::vector<std::string_view>& v) { return {v.begin(), v.end()}; }

//! The models that apply to a trial: thesis when its chains resolve, tracked when the tracked
//! marker clusters are found, cluster when thigh, shank and foot clusters are (never with
//! explicit chains).
std::vector<std::string> applicable_models(const ChainConfig& base, const Trial& trial) {
  std::vector<std::string> out;
  const bool explicit_chains = has_explicit_chains(base);
  if (explicit_chains || base.markerset != "auto" || detection_failure(base, trial).empty()) out.push_back("thesis");
  ChainConfig tracked = base;
  tracked.model = "tracked";
  if (!explicit_chains && detection_failure(tracked, trial).empty()) out.push_back("tracked");
  ChainConfig cluster = base;
  cluster.model = "cluster";
  if (!explicit_chains && detection_failure(cluster, trial).empty()) out.push_back("cluster");
  return out;
}

std::vector<Job> make_jobs(const BenchArgs& a, const ChainConfig& base, const std::vector<BenchTrial>& trials) {
  std::vector<Job> jobs;
  for (std::size_t f = 0; f < trials.size(); ++f) {
    const Trial& trial = trials[f].trial;
    const auto models = a.models.empty() ? applicable_models(base, trial) : a.models;
    if (models.empty()) {
      const std::string who = trials[f].file_subjects > 1
                                  ? " subject " + (trials[f].subject.empty() ? std::string("(unnamed)") : trials[f].subject)
                                  : std::string{};
      std::fprintf(stderr, "bench: %s%s: skipped, no model applies (%s)\n", trial.source.c_str(), who.c_str(),
                   detection_failure(base, trial).c_str());
    }
    for (const auto& model : models) {
      // The tracked and cluster models have no thesis variants: they run once.
      const auto variants = model != "thesis" ? std::vector<std::string>{base.variant}
                            : a.variants.empty() ? names(thesis_variant_names())
                                                 : a.variants;
      for (const auto& variant : variants) {
        // Default: every algorithm the solver library provides.
        for (const auto& algorithm : a.algorithms.empty() ? names(solver_names()) : a.algorithms) {
          Job job{f, base, a.repeat};
          job.config.model = model;
          job.config.variant = variant;
          job.config.algorithm = algorithm;
          jobs.push_back(std::move(job));
        }
      }
    }
  }
  return jobs;
}

BenchResult run_job(const Job& job, const BenchTrial& bench_trial, const Trial* calibration,
                    const std::array<ChainOrigin, 2>& origins) {
  const Trial& trial = bench_trial.trial;
  BenchResult r;
  r.file = trial.source;
  r.subject = bench_trial.subject;
  r.file_subjects = bench_trial.file_subjects;
  r.model = job.config.model;
  r.variant = job.config.model != "thesis" ? "-" : job.config.variant;
  r.algorithm = job.config.algorithm;
  try {
    const auto setup = make_run_setup(job.config, trial, calibration, origins);
    if (!setup) throw UsageError("no chain given and no known marker set (" + detection_failure(job.config, trial) + ")");
    // The heel-less chain runs in the thesis model: the row says so.
    if (setup->model.explicit_set && setup->model.explicit_set->hip_regression) r.model += " (no heel)";
    SolvedTrial run = solve_trial(trial, *setup, job.config, /*keep_frames=*/true);
    if (job.repeat > 1) {
      for (unsigned k = 1; k < job.repeat; ++k) {
        keep_fastest(run.frames, solve_trial(trial, *setup, job.config, /*keep_frames=*/true).frames);
      }
      run.metrics = compute_trial_metrics(run.layouts, run.frames, run.first_evaluated_frame);
    }
    r.frames_solved = frames_solved(run);
    r.frames_total = run.frame_count;
    run.frames.clear();
    r.metrics = std::move(run.metrics);
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  return r;
}

//! Runs every job on `workers` threads (0: one per core); results keep the jobs' order whatever
//! the scheduling.
std::vector<BenchResult> run_all(const std::vector<Job>& jobs, const std::vector<BenchTrial>& trials,
                                 const Trial* calibration, const std::array<ChainOrigin, 2>& origins,
                                 unsigned threads) {
  std::vector<BenchResult> results(jobs.size());
  std::atomic<std::size_t> next{0};
  const std::size_t workers =
      std::clamp<std::size_t>(threads == 0 ? std::thread::hardware_concurrency() : threads, 1, jobs.size());
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < workers; ++w) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < jobs.size(); i = next++) {
        results[i] = run_job(jobs[i], trials[jobs[i].file], calibration, origins);
      }
    });
  }
  for (auto& t : pool) t.join();
  return results;
}

int run_bench(const BenchArgs& a) {
  const ChainConfig base = make_chain_config(a.chain);
  const std::vector<BenchTrial> trials = load_bench_trials(a.files);
  std::optional<Trial> calibration;
  if (base.calibration.kind == CalibrationKind::Trial) calibration = load_trial(base.calibration.trial);
  const auto jobs = make_jobs(a, base, trials);
  if (jobs.empty()) throw UsageError("bench: no model applies to the given files (give --joints-left/--joints-right)");
  const auto results = run_all(jobs, trials, calibration ? &*calibration : nullptr, chain_origins(a.chain), a.jobs);
  if (a.json) {
    std::fputs((bench_json(results).dump(2) + "\n").c_str(), stdout);
  } else {
    std::fputs(bench_markdown(results).c_str(), stdout);
  }
  for (const auto& r : results) {
    if (!r.error.empty()) std::fprintf(stderr, "bench: %s %s/%s/%s failed: %s\n", r.file.c_str(), r.model.c_str(),
                                       r.variant.c_str(), r.algorithm.c_str(), r.error.c_str());
  }
  const bool all_failed = std::all_of(results.begin(), results.end(), [](const auto& r) { return !r.error.empty(); });
  return all_failed ? 2 : 0;
}

}  // namespace

void add_bench(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("bench", "run models x variants x algorithms on trials; print a leaderboard");
  auto a = std::make_shared<BenchArgs>();
  cmd->add_option("FILES", a->files, "trials (C3D or TRC)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--models", a->models, "thesis, tracked, cluster (default: all that apply)")
      ->delimiter(',')
      ->check(CLI::IsMember(std::vector<std::string>{"thesis", "tracked", "cluster"}));
  cmd->add_option("--algorithms", a->algorithms, "fabrik, ccd, analytic, lsq (default: all that are built)")
      ->delimiter(',')
      ->check(CLI::IsMember(names(algorithm_names())));
  cmd->add_option("--variants", a->variants, "unconstrained, sacrum, constrained, prior (default: all)")
      ->delimiter(',')
      ->check(CLI::IsMember(names(thesis_variant_names())));
  add_chain_options(*cmd, a->chain);
  cmd->add_flag("--json", a->json, "print the results as JSON instead of a Markdown table");
  cmd->add_option("--jobs", a->jobs,
                  "runs at once (default 0: one per core); 1 times every frame with the other cores free")
      ->check(CLI::Range(0U, 256U));
  cmd->add_option("--repeat", a->repeat,
                  "solve each run this many times and time each frame by its fastest solve (default 1)")
      ->check(CLI::Range(1U, 100U));
  cmd->callback([a, &exit_code] { exit_code = run_bench(*a); });
}

}  // namespace legik::cli
