// `legik combine OUT.c3d IN... --names A,B [--offset X,Y,Z ...] [--shift SECONDS ...]`: several
// recordings as one recording of several people (prefixed labels, SUBJECTS:NAMES), for testing a
// multi-person pipeline (legik solve, legikd replay, legik natnet-sim) on real single-person trials.
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "protocol/c3d_file.hpp"
#include "protocol/file_error.hpp"
#include "protocol/subjects.hpp"
#include "tools/commands.hpp"

namespace legik::cli {
namespace {

struct CombineArgs {
  std::string output;
  std::vector<std::string> inputs;
  std::vector<std::string> names;
  std::vector<double> offsets;  //!< x,y,z per input, metres
  std::vector<double> shifts;   //!< seconds per input
};

int run_combine(const CombineArgs& a) {
  const std::size_t n = a.inputs.size();
  if (a.names.size() != n) {
    throw UsageError(fmt::format("--names: {} names for {} inputs (one per input, e.g. --names A,B)", a.names.size(), n));
  }
  if (!a.offsets.empty() && a.offsets.size() != 3 * n) {
    throw UsageError(fmt::format("--offset: {} values for {} inputs (x,y,z metres per input)", a.offsets.size(), n));
  }
  if (!a.shifts.empty() && a.shifts.size() != n) {
    throw UsageError(fmt::format("--shift: {} values for {} inputs (seconds per input)", a.shifts.size(), n));
  }
  std::vector<Trial> trials;
  trials.reserve(n);
  for (const auto& f : a.inputs) trials.push_back(load_trial(f));
  std::vector<SubjectPart> parts;
  for (std::size_t i = 0; i < n; ++i) {
    SubjectPart p{&trials[i], a.names[i]};
    if (!a.offsets.empty()) p.offset = Marker{a.offsets[3 * i], a.offsets[3 * i + 1], a.offsets[3 * i + 2]};
    const double shift = a.shifts.empty() ? 0.0 : a.shifts[i];
    if (!(shift >= 0.0) || !std::isfinite(shift)) {
      throw UsageError(fmt::format("--shift: {} for {} must be a number of seconds >= 0", shift, a.names[i]));
    }
    p.frame_shift = static_cast<std::size_t>(std::llround(shift * trials[i].rate));
    parts.push_back(std::move(p));
  }
  Trial combined;
  try {
    combined = combine_subjects(parts);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  write_c3d(c3d_from_trial(combined), a.output);
  fmt::print("{}: {} subjects, {} points, {} frames at {} Hz\n", a.output, n, combined.labels.size(),
             combined.frame_count, combined.rate);
  return 0;
}

}  // namespace

void add_combine(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("combine", "several trials as one recording of several people (Name:LABEL)");
  auto a = std::make_shared<CombineArgs>();
  cmd->add_option("OUT", a->output, "output C3D")->required();
  cmd->add_option("IN", a->inputs, "input trials (C3D or TRC), same frame rate")->required()->check(CLI::ExistingFile);
  cmd->add_option("--names", a->names, "one subject name per input (labels become Name:LABEL)")
      ->delimiter(',')
      ->required();
  cmd->add_option("--offset", a->offsets, "x,y,z metres added to each input's markers, inputs in order")
      ->delimiter(',');
  cmd->add_option("--shift", a->shifts, "seconds each input starts after the first frame, inputs in order")
      ->delimiter(',');
  cmd->callback([a, &exit_code] { exit_code = run_combine(*a); });
}

}  // namespace legik::cli
