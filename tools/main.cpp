// legik: the offline benchmark environment (inspect, synth, solve, bench, natnet tools).
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "legik/version.hpp"
#include "tools/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"legik: lower-body inverse kinematics for motion capture"};
  app.set_version_flag("--version", std::string("legik ") + legik::kVersion);
  app.require_subcommand(1);

  int exit_code = 0;
  // Each subcommand registers itself here (tools/cmd_<name>.cpp).
  legik::cli::add_solve(app, exit_code);
  legik::cli::add_bench(app, exit_code);
  legik::cli::add_synth(app, exit_code);
  legik::cli::add_natnet(app, exit_code);
  legik::cli::add_inspect(app, exit_code);
  legik::cli::add_combine(app, exit_code);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "legik: %s (see legik --help)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    // The only catch-all: every error reaches the user as one line, exit code 2.
    std::fprintf(stderr, "legik: %s\n", e.what());
    return 2;
  }
  return exit_code;
}
