// mpscave: parse the command line, run the command, turn errors into exit codes.
//   0 success, 1 unexpected error, 2 bad input (scene file, arguments), 4 simulation failure.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "SimulateCommand.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/Scene.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mpscave: stand inside water scenes simulated live with MPS"};
  app.require_subcommand(1);

  mpscave::app::SimulateOptions simulate;
  CLI::App* sim = app.add_subcommand("simulate", "Run a scene and write ParaView output and diagnostics");
  sim->add_option("scene", simulate.scene, "Scene file (JSON)")->required();
  sim->add_option("--out", simulate.out, "Output folder")->required();
  sim->add_option("--until", simulate.until, "Stop at this simulated time (s) instead of the scene's end")
      ->check(CLI::NonNegativeNumber);
  sim->add_option("--threads", simulate.threads, "Worker threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  sim->add_flag("--quiet", simulate.quiet, "No progress display");

  CLI::App* params = app.add_subcommand("scene-params", "Print the scene file parameter table (Markdown)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*sim) return mpscave::app::runSimulateCommand(simulate);
    if (*params) {
      std::fputs(mpscave::sim::sceneParameterTable().c_str(), stdout);
      return 0;
    }
  } catch (const mpscave::sim::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
