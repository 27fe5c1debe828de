#pragma once

// The subcommands of the `legik` CLI. Each lives in its own tools/cmd_<name>.cpp and registers
// itself on the app; its callback stores the process exit code in `exit_code`.

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace legik::cli {

//! A bad command line or input that the user must fix: printed as one line, exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! `legik solve IN OUT.c3d [options]`: the thesis's program (tools/cmd_solve.cpp).
void add_solve(CLI::App& app, int& exit_code);
//! `legik bench FILES... [options]`: the leaderboard (tools/cmd_bench.cpp).
void add_bench(CLI::App& app, int& exit_code);
//! `legik synth OUT.c3d [options]`: the synthetic gait trial (tools/cmd_synth.cpp).
void add_synth(CLI::App& app, int& exit_code);
//! `legik natnet dump` and `legik natnet-sim` (tools/cmd_natnet.cpp).
void add_natnet(CLI::App& app, int& exit_code);
//! legik inspect FILE [--json] [--frame K] (tools/cmd_inspect.cpp).
void add_inspect(CLI::App& app, int& exit_code);
//! `legik combine OUT.c3d IN... --names ...`: a multi-person recording (tools/cmd_combine.cpp).
void add_combine(CLI::App& app, int& exit_code);

}  // namespace legik::cli
