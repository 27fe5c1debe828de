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

//! legik inspect FILE [--json] [--frame K] (tools/cmd_inspect.cpp).
void add_inspect(CLI::App& app, int& exit_code);

}  // namespace legik::cli
