// `legik solve IN OUT.c3d [options]`: the thesis's ./IKAlgorithms, with its options kept.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "config/thesis_syntax.hpp"
#include "protocol/subjects.hpp"
#include "tools/chain_options.hpp"
#include "tools/commands.hpp"
#include "tools/input_file.hpp"
#include "tools/output_set.hpp"
#include "tools/progress.hpp"
#include "tools/report_html.hpp"
#include "tools/run_setup.hpp"
#include "tools/solve_outputs.hpp"
#include "tools/solve_pipeline.hpp"
#include "tools/solved_points.hpp"

namespace legik::cli {
namespace {

struct SolveArgs {
  std::string input;
  std::string output;
  std::string results = "result";
  std::string report;
  std::string model;
  std::string algorithm;
  std::string variant;
  bool unconstrained = false;
  bool constrained = false;
  bool sacrum = false;
  bool test = false;
  bool quiet = false;
  ChainOptions chain;
};

std::vector<std::string> names(const std::vector<std::string_view>& v) { return {v.begin(), v.end()}; }

bool has_constraints(const ChainConfig& c) {
  return (c.left && !c.left->constraints.empty()) || (c.right && !c.right->constraints.empty());
}

//! The config file, then every option over it; -u/-c/-s are the thesis's names for --variant.
ChainConfig final_config(const SolveArgs& a) {
  ChainConfig c = make_chain_config(a.chain);
  if (!a.model.empty()) c.model = a.model;
  if (!a.algorithm.empty()) c.algorithm = a.algorithm;
  std::string variant = a.variant;
  if (a.unconstrained) variant = "unconstrained";
  if (a.constrained) variant = "constrained";
  if (a.sacrum) variant = "sacrum";
  if (!variant.empty()) {
    c.variant = variant;
  } else if (has_constraints(c) && (c.variant == "unconstrained" || c.variant == "auto")) {
    c.variant = "constrained";  // constraints given: the thesis's -c is implied
  }
  if (has_constraints(c) && c.variant != "constrained") {
    throw UsageError("joint constraints need the constrained variant (-c), not " + c.variant);
  }
  return c;
}

//! -t: the bundled sample with the thesis's chain preselected (Plug-in Gait labels).
void apply_test_run(SolveArgs& a) {
  a.input = sample_trial_path().string();
  if (a.output.empty()) a.output = (std::filesystem::path(a.results) / "synthetic_walk_test.c3d").string();
  if (a.chain.joints_left.empty() && a.chain.joints_right.empty() && a.chain.config_file.empty()) {
    a.chain.joints_left = "{LASI;LKNE;LHEE;LTOE}";
    a.chain.joints_right = "{RASI;RKNE;RHEE;RTOE}";
  }
}

//! The thesis's interactive flow: list the points, ask for each leg's joints.
void ask_for_chains(ChainConfig& config, const Trial& trial) {
  std::fprintf(stderr, "%s: no chain given and no known marker set. Points:\n", trial.source.c_str());
  for (std::size_t i = 0; i < trial.labels.size(); ++i) std::fprintf(stderr, "  %3zu  %s\n", i, trial.labels[i].c_str());
  const std::array<std::pair<const char*, std::optional<ChainSpec>*>, 2> legs{
      {{"left", &config.left}, {"right", &config.right}}};
  for (const auto& [side, chain] : legs) {
    for (;;) {
      std::fprintf(stderr, "%s leg joints, root first, e.g. {0;4;8;10}: ", side);
      std::string line;
      if (!std::getline(std::cin, line)) throw UsageError(std::string("no --joints-") + side + " given");
      try {
        ChainSpec spec;
        spec.joints = parse_joint_list(line, std::string("--joints-") + side);
        if (*chain) spec.constraints = (*chain)->constraints;
        *chain = spec;
        break;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
      }
    }
  }
}

RunSetup setup_for(const SolveArgs& a, ChainConfig& config, const Trial& trial, const Trial* calibration,
                   Progress& progress) {
  const auto origins = chain_origins(a.chain);
  if (auto setup = make_run_setup(config, trial, calibration, origins)) return *setup;
  if (!interactive_terminal()) {
    throw UsageError("missing --joints-left and --joints-right: no chain given and no known marker set in " +
                     trial.source + " (" + detection_failure(config, trial) + ")");
  }
  progress.finish();
  ask_for_chains(config, trial);
  if (auto setup = make_run_setup(config, trial, calibration, origins)) return *setup;
  throw UsageError("missing --joints-left and --joints-right");
}

void probe_outputs(const SolveArgs& a, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--results " + dir.string() + ": cannot create the directory: " + ec.message());
  OutputSet::probe(a.output);
  OutputSet::probe(dir / "summary.json");
  if (!a.report.empty()) OutputSet::probe(a.report);
}

//! Wall-clock seconds of each phase of one solve.
struct Timings {
  double read = 0.0;
  double run = 0.0;  //!< the leg models over the whole trial: calibration, every frame, metrics
  double write = 0.0;
  double format = 0.0;  //!< of write: building the C3D and CSV/JSON/HTML bytes in memory
  double total = 0.0;
};

void print_summary(const SolveArgs& a, const SolvedTrial& run, const Timings& t) {
  const auto& m = run.metrics;
  fmt::print("{}{} -> {}: model {} / {} / {}, marker set {}\n", run.source,
             run.subject_prefix.empty() ? "" : " subject " + run.subject, a.output, run.model, run.variant, run.algorithm,
             run.markerset);
  fmt::print("frames: {} total, {} in the calibration window, {} evaluated, {} solved\n", run.frame_count,
             m.first_evaluated_frame, m.frames_evaluated, frames_solved(run));
  for (const auto& p : m.points) {
    fmt::print("  {:<18} mean {:7.2f} cm  p95 {:7.2f} cm  max {:7.2f} cm\n", p.name, 100 * p.magnitude.mean,
               100 * p.magnitude.p95, 100 * p.magnitude.max);
  }
  // Per-frame solve times as each frame measured itself (both legs), and the whole frame loop.
  fmt::print("solve: p50 {:.2f} us, p99 {:.2f} us per frame (evaluated frames)\n", m.frame_solve_us.median,
             m.frame_solve_us.p99);
  const auto per_s = [&](double s) { return s > 0 ? static_cast<double>(run.loop.frames) / s : 0.0; };
  fmt::print("solve loop: {} frames in {:.1f} ms wall, {:.1f} ms CPU: {:.0f} frames/s wall, {:.0f} frames/s CPU\n",
             run.loop.frames, 1e3 * run.loop.wall_s, 1e3 * run.loop.cpu_s, per_s(run.loop.wall_s),
             per_s(run.loop.cpu_s));
  fmt::print("time: read {:.1f} ms, run {:.1f} ms (calibration, solve loop, metrics), write {:.1f} ms "
             "(format {:.1f}, write + fsync + rename {:.1f}), total {:.1f} ms\n",
             1e3 * t.read, 1e3 * t.run, 1e3 * t.write, 1e3 * t.format, 1e3 * (t.write - t.format), 1e3 * t.total);
  fmt::print("results: {}/{{distances,delta,summary}}.csv, summary.json{}\n", a.results,
             a.report.empty() ? "" : ", " + a.report);
}

//! One subject's solve, or why it was skipped.
struct SubjectSolve {
  std::string name;
  std::optional<SolvedTrial> run;
  std::string skipped;  //!< non-empty: the reason no solve was made
};

std::string subject_display(const std::string& name) { return name.empty() ? "(unnamed)" : name; }

//! The calibration trial's part for this subject: its points when it has the same prefix, else all.
Trial calibration_for(const Trial& calibration, const Subject& subject) {
  for (const Subject& s : find_subjects(calibration)) {
    if (s.prefix == subject.prefix) return subject_trial(calibration, s);
  }
  return calibration;
}

//! Every subject of the recording (protocol/subjects.hpp). A file of one subject is solved as
//! before: a missing chain is asked for or is an error. With several, each is solved on its own
//! points with the prefix taken off (explicit chains then name unprefixed labels and apply to every
//! subject); a subject whose markers no protocol matches or that cannot be solved is skipped with
//! its reason; none solved is an error.
std::vector<SubjectSolve> solve_subjects(const SolveArgs& a, ChainConfig& config, const Trial& trial,
                                         const Trial* calibration, Progress& progress) {
  const std::vector<Subject> subjects = find_subjects(trial);
  std::vector<SubjectSolve> out;
  const bool several = subjects.size() > 1;
  progress.add_steps(static_cast<int>(subjects.size()) - 1);
  for (const Subject& subject : subjects) {
    // One subject: the trial as it is (explicit chains name its labels, prefixes included).
    std::optional<Trial> own;
    std::optional<Trial> calib;
    if (several) {
      own = subject_trial(trial, subject);
      if (calibration) calib = calibration_for(*calibration, subject);
    }
    const Trial& one = several ? *own : trial;
    const Trial* calib_ptr = several && calib ? &*calib : calibration;
    SubjectSolve solved{subject.name, std::nullopt, {}};
    std::optional<RunSetup> setup;
    if (!several) {
      setup = setup_for(a, config, one, calib_ptr, progress);
    } else {
      try {
        setup = make_run_setup(config, one, calib_ptr, chain_origins(a.chain));
        if (!setup) solved.skipped = detection_failure(config, one);
      } catch (const UsageError& e) {
        solved.skipped = e.what();
      }
    }
    if (setup) {
      if (!a.quiet && !setup->markerset_note.empty()) {
        std::fprintf(stderr, "markerset auto%s: picked %s (%s)\n",
                     several ? (" for " + subject_display(subject.name)).c_str() : "", setup->markerset.c_str(),
                     setup->markerset_note.c_str());
      }
      if (!a.quiet && !setup->model_note.empty()) std::fprintf(stderr, "%s\n", setup->model_note.c_str());
      progress.step(fmt::format("solving {} frames{}", one.frame_count,
                                several ? " of " + subject_display(subject.name) : ""));
      try {
        solved.run = solve_trial(one, *setup, config, /*keep_frames=*/true,
                                 [&progress](std::size_t done, std::size_t total) { progress.advance(done, total); });
        solved.run->subject = subject.name;
        if (!a.quiet && !solved.run->calibration_note.empty()) {
          std::fprintf(stderr, "calibration: %s\n", solved.run->calibration_note.c_str());
        }
        if (several) solved.run->subject_prefix = subject.prefix;  // one subject: its labels keep it
      } catch (const std::exception& e) {
        if (!several) throw;
        solved.skipped = e.what();
      }
    }
    out.push_back(std::move(solved));
  }
  if (std::none_of(out.begin(), out.end(), [](const SubjectSolve& s) { return s.run.has_value(); })) {
    std::string why;
    for (const SubjectSolve& s : out) why += "; subject " + subject_display(s.name) + ": " + s.skipped;
    throw UsageError("no subject of " + trial.source + " could be solved" + why);
  }
  return out;
}

//! A CSV with a leading `subject` column: the header from the first subject's text, then every row.
void append_with_subject(std::string& out, const std::string& csv, const std::string& subject) {
  std::size_t line = 0;
  for (std::size_t pos = 0; pos < csv.size();) {
    const std::size_t end = std::min(csv.find('\n', pos), csv.size());
    if (line > 0 || out.empty()) out += (line == 0 ? std::string("subject") : subject) + "," + csv.substr(pos, end - pos) + "\n";
    pos = end + 1;
    ++line;
  }
}

//! The report of each subject beside the requested one: report.html -> report.<subject>.html.
std::filesystem::path subject_report_path(const std::filesystem::path& report, const std::string& subject) {
  std::filesystem::path p = report;
  p.replace_filename(report.stem().string() + "." + (subject.empty() ? std::string("unnamed") : subject) +
                     report.extension().string());
  return p;
}

int run_solve(SolveArgs a) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  if (a.test) apply_test_run(a);
  if (a.input.empty() || a.output.empty()) throw UsageError("solve needs IN and OUT.c3d (or -t)");
  ChainConfig config = final_config(a);
  const std::filesystem::path dir = a.results;
  probe_outputs(a, dir);
  Progress progress(a.quiet, 3);
  progress.step("reading " + a.input);
  Timings time;
  const auto seconds_since = [](Clock::time_point from) {
    return std::chrono::duration<double>(Clock::now() - from).count();
  };
  const auto t_read = Clock::now();
  InputFile in = load_input(a.input);
  time.read = seconds_since(t_read);
  std::optional<Trial> calibration;
  if (config.calibration.kind == CalibrationKind::Trial) calibration = load_trial(config.calibration.trial);
  const auto t_run = Clock::now();
  const std::vector<SubjectSolve> subjects =
      solve_subjects(a, config, in.trial, calibration ? &*calibration : nullptr, progress);
  std::vector<const SolvedTrial*> runs;
  nlohmann::json skipped = nlohmann::json::array();
  for (const SubjectSolve& s : subjects) {
    if (s.run) {
      runs.push_back(&*s.run);
    } else {
      skipped.push_back({{"subject", s.name}, {"reason", s.skipped}});
    }
  }
  time.run = seconds_since(t_run);
  progress.step("writing results");
  const auto t_write = Clock::now();
  for (const SolvedTrial* run : runs) add_solved_points(in.c3d, *run);
  OutputSet out;
  out.add(a.output, encode_c3d(in.c3d));
  if (runs.size() == 1) {
    const SolvedTrial& run = *runs.front();
    out.add(dir / "distances.csv", distances_csv(run));
    out.add(dir / "delta.csv", delta_csv(run));
    out.add(dir / "summary.csv", summary_csv(run));
    nlohmann::json summary = summary_json(run);
    if (!skipped.empty()) summary["skipped_subjects"] = skipped;
    out.add(dir / "summary.json", summary.dump(2) + "\n");
    if (!a.report.empty()) out.add(a.report, report_html(run));
  } else {
    std::string distances;
    std::string delta;
    std::string stats;
    nlohmann::json summary = {{"file", in.trial.source}, {"subjects", nlohmann::json::array()},
                              {"skipped_subjects", skipped}};
    for (const SolvedTrial* run : runs) {
      append_with_subject(distances, distances_csv(*run), run->subject);
      append_with_subject(delta, delta_csv(*run), run->subject);
      append_with_subject(stats, summary_csv(*run), run->subject);
      summary["subjects"].push_back(summary_json(*run));
      if (!a.report.empty()) out.add(subject_report_path(a.report, run->subject), report_html(*run));
    }
    out.add(dir / "distances.csv", distances);
    out.add(dir / "delta.csv", delta);
    out.add(dir / "summary.csv", stats);
    out.add(dir / "summary.json", summary.dump(2) + "\n");
  }
  time.format = seconds_since(t_write);
  out.commit();
  time.write = seconds_since(t_write);
  time.total = seconds_since(t0);
  progress.finish();
  for (const SubjectSolve& s : subjects) {
    if (!s.run) std::fprintf(stderr, "subject %s skipped: %s\n", subject_display(s.name).c_str(), s.skipped.c_str());
  }
  if (!a.quiet) {
    for (const SolvedTrial* run : runs) print_summary(a, *run, time);
  }
  return 0;
}

}  // namespace

void add_solve(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("solve", "solve the leg chains of a C3D/TRC trial; write OUT.c3d + CSV results");
  auto a = std::make_shared<SolveArgs>();
  cmd->add_option("IN", a->input, "input trial (C3D or TRC)");
  cmd->add_option("OUT", a->output, "output C3D: the input plus each solved joint as <label>_<algorithm>");
  auto* u = cmd->add_flag("-u", a->unconstrained, "unconstrained chains (the thesis's -u)");
  auto* c = cmd->add_flag("-c", a->constrained, "constrained chains: per-joint limits (the thesis's -c)");
  auto* s = cmd->add_flag("-s", a->sacrum, "both chains start at the sacrum between the waist markers (-s)");
  auto* v = cmd->add_option("--variant", a->variant, "unconstrained | sacrum | constrained | prior (thesis model; default prior under --model auto, unconstrained under --model thesis)")
                ->check(CLI::IsMember(names(variant_names())));
  u->excludes(c)->excludes(s)->excludes(v);
  c->excludes(s)->excludes(v);
  s->excludes(v);
  cmd->add_flag("-t", a->test, "test run: the bundled synthetic_walk.c3d with the thesis chain preselected");
  cmd->add_option("--model", a->model, "auto | thesis | tracked | cluster (default auto: tracked where its markers exist, else cluster where thigh, shank and foot clusters exist, else thesis with the prior)")->check(CLI::IsMember(names(model_names())));
  cmd->add_option("--algorithm", a->algorithm, "fabrik | ccd | analytic | lsq (default fabrik)")
      ->check(CLI::IsMember(names(algorithm_names())));
  add_chain_options(*cmd, a->chain);
  cmd->add_option("--results", a->results, "directory for distances.csv, delta.csv, summary.csv/json")
      ->capture_default_str();
  cmd->add_option("--report", a->report, "also write a self-contained HTML report with the plots");
  cmd->add_flag("--quiet", a->quiet, "print nothing but errors");
  cmd->callback([a, &exit_code] { exit_code = run_solve(*a); });
}

}  // namespace legik::cli
