#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace legik::test {

struct CliResult {
  int exit_code = -1;
  std::string out;  //!< everything written to stdout
  std::string err;  //!< everything written to stderr
};

//! Runs the `legik` binary with `args` (no shell interpretation of them), stdin from /dev/null,
//! in `cwd` (default: the current directory), and waits for it.
[[nodiscard]] CliResult run_cli(const std::vector<std::string>& args, const std::filesystem::path& cwd = {});

//! The whole content of a file ("" when it cannot be read).
[[nodiscard]] std::string read_file(const std::filesystem::path& path);

}  // namespace legik::test
