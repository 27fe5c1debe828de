// `legik synth OUT.c3d [options]`: writes the synthetic gait trial (solver/synthetic_trial.hpp).
#include <array>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "protocol/c3d_file.hpp"
#include "solver/synthetic_trial.hpp"
#include "tools/commands.hpp"

namespace legik::cli {
namespace {

struct SynthArgs {
  std::string output;
  std::string marker_set = "plugin-gait";
  std::string motion = "walk";
  std::string seed = "1";
  SynthOptions options;
};

//! validate_synth_options() names SynthOptions fields; the user typed the option names.
std::string with_option_names(std::string message) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 5> kNames{{
      {"seconds * rate", "--seconds * --rate"},
      {"seconds", "--seconds"},
      {"rate", "--rate"},
      {"noise_mm", "--noise-mm"},
      {"height_m", "--height"},
  }};
  for (const auto& [field, option] : kNames) {
    if (message.starts_with(field) && message.size() > field.size() && message[field.size()] == ' ') {
      return std::string(option) + message.substr(field.size());
    }
  }
  return message;
}

SynthOptions checked_options(const SynthArgs& a) {
  SynthOptions o = a.options;
  const auto set = parse_marker_set(a.marker_set);
  if (!set) {
    throw UsageError("--markerset: unknown marker set '" + a.marker_set +
                     "' (plugin-gait, optitrack-baseline, rizzoli, cast)");
  }
  o.marker_set = *set;
  const auto motion = parse_motion(a.motion);
  if (!motion) throw UsageError("--motion: unknown motion '" + a.motion + "' (walk, jog)");
  o.motion = *motion;
  const auto [end, ec] = std::from_chars(a.seed.data(), a.seed.data() + a.seed.size(), o.seed);
  if (ec != std::errc{} || end != a.seed.data() + a.seed.size() || a.seed.empty()) {
    throw UsageError("--seed must be a whole number in [0, 18446744073709551615], got '" + a.seed + "'");
  }
  try {
    validate_synth_options(o);
  } catch (const std::invalid_argument& e) {
    throw UsageError(with_option_names(e.what()));
  }
  const std::filesystem::path out(a.output);
  std::string ext = out.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".c3d") throw UsageError("OUT must name a .c3d file, got '" + a.output + "'");
  return o;
}

void run_synth(const SynthArgs& a) {
  const SynthOptions o = checked_options(a);
  const Trial trial = make_synthetic_trial(o);
  const std::filesystem::path out(a.output);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  write_c3d(c3d_from_trial(trial), out);
  std::printf("%s: %zu frames at %g Hz, %zu points (%s %s, noise %g mm, seed %llu)\n",
              a.output.c_str(), trial.frame_count, trial.rate, trial.point_count(),
              std::string(to_string(o.marker_set)).c_str(), std::string(to_string(o.motion)).c_str(),
              o.noise_mm, static_cast<unsigned long long>(o.seed));
}

}  // namespace

void add_synth(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "Write a synthetic walking or jogging trial (markers + true joint centres) as C3D");
  cmd->add_option("OUT", args->output, "output .c3d file")->required();
  cmd->add_option("--markerset", args->marker_set,
                  "plugin-gait | optitrack-baseline | rizzoli | cast (segment clusters, no knee marker)")
      ->capture_default_str();
  cmd->add_option("--seconds", args->options.seconds, "duration in seconds, (0, 3600]")
      ->capture_default_str();
  cmd->add_option("--rate", args->options.rate, "frames per second, [1, 10000]")
      ->capture_default_str();
  cmd->add_option("--noise-mm", args->options.noise_mm,
                  "Gaussian marker noise, standard deviation in mm, [0, 100]")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the noise generator (unsigned 64-bit)")
      ->capture_default_str();
  cmd->add_option("--motion", args->motion, "walk | jog")->capture_default_str();
  cmd->add_option("--height", args->options.height_m, "subject height in metres, [1, 2.5]")
      ->capture_default_str();
  cmd->callback([args, &exit_code] {
    run_synth(*args);
    exit_code = 0;
  });
}

}  // namespace legik::cli
