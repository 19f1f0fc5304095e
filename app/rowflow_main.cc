// rowflow: optimization and calibration workbench for the hydrodynamics of
// rowing boats (Formaggia, Miglio, Mola & Scotti, MOX 16/2008).
//
// Sample runs:
//   rowflow simulate experiments/wave_angle.toml --out out/wave_angle
#include <CLI/CLI.hpp>

#include "app/simulate_command.h"

int main(int argc, char** argv) {
  CLI::App app{"rowflow: free-surface flow, hull constraint and scull dynamics workbench"};
  app.require_subcommand(1);

  rowflow::app::SimulateArgs sim;
  CLI::App* simulate = app.add_subcommand("simulate", "run a case file and write its outputs");
  simulate->add_option("case", sim.case_path, "case file (TOML)")->required()->check(CLI::ExistingFile);
  simulate->add_option("--out", sim.out_dir, "output directory")->required();
  simulate->add_flag("--quiet", sim.quiet, "no progress output");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;  // bad input: nothing was written
  }
  if (simulate->parsed()) return rowflow::app::RunSimulate(sim);
  return 2;
}
