// rowflow: optimization and calibration workbench for the hydrodynamics of
// rowing boats (Formaggia, Miglio, Mola & Scotti, MOX 16/2008).
//
// Sample runs:
//   rowflow simulate experiments/wave_angle.toml --out out/wave_angle
//   rowflow parameters experiments/quad_scull.toml
//   rowflow gradient experiments/quad_measured_kinematics.toml --objective mean_speed_m_s --out out/g
//   rowflow simulate experiments/quad_scull.toml --set stroke.rate_spm=36 --out out/q36
//   rowflow optimize experiments/quad_study.toml --out out/quad_study
//   rowflow synthesize experiments/quad_scull.toml --noise-m 0.002 --out out/waves.nc
//   mpirun -np 2 rowflow sensitivity experiments/quad_sensitivity.toml --out out/quad_sensitivity
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "app/calibrate_command.h"
#include "app/gradient_command.h"
#include "app/optimize_command.h"
#include "app/sensitivity_command.h"
#include "app/simulate_command.h"
#include "app/synthesize_command.h"

int main(int argc, char** argv) {
  CLI::App app{"rowflow: free-surface flow, hull constraint and scull dynamics workbench"};
  app.require_subcommand(1);

  rowflow::app::SimulateArgs sim;
  CLI::App* simulate = app.add_subcommand("simulate", "run a case file and write its outputs");
  simulate->add_option("case", sim.case_path, "case file (TOML)")->required()->check(CLI::ExistingFile);
  simulate->add_option("--out", sim.out_dir, "output directory")->required();
  simulate->add_flag("--quiet", sim.quiet, "no progress output");
  simulate->add_option("--set", sim.sets, "scull cases: parameter NAME=VALUE (repeatable)");
  simulate->add_option("--restart", sim.restart_path, "scull cases: start from this checkpoint")
      ->check(CLI::ExistingFile);
  simulate->add_option("--checkpoint-out", sim.checkpoint_out_path,
                       "scull cases: write the final state to this checkpoint file");

  rowflow::app::ParametersArgs par;
  CLI::App* parameters =
      app.add_subcommand("parameters", "list the forward-model parameters of a scull case");
  parameters->add_option("case", par.case_path, "case file (TOML)")->required()->check(CLI::ExistingFile);
  parameters->add_flag("--json", par.json, "print JSON instead of a table");

  rowflow::app::GradientArgs grad;
  CLI::App* gradient = app.add_subcommand(
      "gradient", "gradient of an objective over a scull case's outputs (adjoint, tangent or finite differences)");
  gradient->add_option("case", grad.case_path, "case file (TOML)")->required()->check(CLI::ExistingFile);
  gradient->add_option("--objective", grad.objective, "output name or weighted sum, e.g. mean_speed_m_s")
      ->required();
  gradient->add_option("--method", grad.method, "adjoint (default), tangent or fd")
      ->check(CLI::IsMember({"adjoint", "tangent", "fd"}));
  gradient->add_option("--out", grad.out_dir, "output directory")->required();
  gradient->add_option("--parameters", grad.parameters, "registry names (default: all)")->delimiter(',');
  gradient->add_option("--step", grad.relative_step, "step relative to each parameter's range");
  gradient->add_option("--strokes", grad.strokes, "fixed run length in strokes");
  gradient->add_option("--threads", grad.threads, "worker threads");
  gradient->add_option("--set", grad.sets, "parameter NAME=VALUE at the point (repeatable)");
  gradient->add_option("--start", grad.start_path,
                       "checkpoint (simulate --checkpoint-out) every run starts from")
      ->check(CLI::ExistingFile);
  gradient->add_flag("--check", grad.check,
                     "compare adjoint, tangent and fd; last line: the largest relative error");
  gradient->add_flag("--quiet", grad.quiet, "no progress output");

  rowflow::app::OptimizeArgs opt;
  CLI::App* optimize = app.add_subcommand(
      "optimize", "run a study: optimize design variables of a case with NLopt or Ipopt");
  optimize->add_option("study", opt.study_path, "study file (TOML)")->required()->check(CLI::ExistingFile);
  optimize->add_option("--out", opt.out_dir, "output directory")->required();
  optimize->add_flag("--resume", opt.resume, "continue DIR/history.csv without repeating its evaluations");
  optimize->add_flag("--quiet", opt.quiet, "no progress output");

  rowflow::app::SynthesizeArgs syn;
  CLI::App* synthesize = app.add_subcommand(
      "synthesize", "wave data for twin experiments: a scull case's waves as stereo video would give them");
  synthesize->add_option("case", syn.case_path, "scull case file (TOML), flow mode")->required()->check(CLI::ExistingFile);
  synthesize->add_option("--out", syn.out_path, "data file (.nc); the track and provenance go beside it")->required();
  synthesize->add_option("--set", syn.sets, "parameter NAME=VALUE of the truth (repeatable)");
  synthesize->add_option("--noise-m", syn.video.noise_m, "standard deviation of the added noise, m [0]");
  synthesize->add_option("--seed", syn.video.seed, "seed of the noise and the glare patches [1]");
  synthesize->add_option("--frame", syn.video.frame, "data frame: earth_fixed | boat_fixed [earth_fixed]");
  synthesize->add_option("--fov", syn.fov, "field of view x_min,x_max,y_min,y_max in the data frame, m [-4,4,-2,2]")
      ->delimiter(',');
  synthesize->add_option("--pixel-m", syn.video.pixel_m, "pixel spacing, m [0.1]");
  synthesize->add_option("--frame-rate-hz", syn.video.frame_rate_hz, "frame rate, Hz [15]");
  synthesize->add_option("--start-s", syn.video.start_s, "first frame's model time, s [0]");
  synthesize->add_option("--hull-margin-m", syn.video.hull_margin_m, "masked margin around the hull, m [0.1]");
  synthesize->add_option("--glare", syn.video.glare_patches, "number of glare patches [2]");
  synthesize->add_option("--glare-radius-m", syn.video.glare_radius_m, "glare patch radius, m [0.3]");
  synthesize->add_option("--track-noise-surge-m", syn.noise.surge_m, "standard deviation of the track's surge noise, m [0]");
  synthesize->add_option("--track-noise-heave-m", syn.noise.heave_m, "standard deviation of the track's heave noise, m [0]");
  synthesize->add_option("--track-noise-pitch-rad", syn.noise.pitch_rad,
                         "standard deviation of the track's pitch noise, rad [0]");
  synthesize->add_option("--time-offset-s", syn.noise.time_offset_s,
                         "the data's clock lags the model's by this, s (data time = model time - offset) [0]");
  synthesize->add_option("--datum-offset-m", syn.noise.datum_offset_m,
                         "the data's elevation zero lies this far below the model's, m (data = eta + offset) [0]");
  synthesize->add_flag("--quiet", syn.quiet, "no progress output");

  rowflow::app::CalibrateArgs cal;
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "fit a scull case's Chezy coefficient and drag constants to wave frames (Ceres)");
  calibrate->add_option("study", cal.study_path, "calibration study file (TOML)")->required()->check(CLI::ExistingFile);
  calibrate->add_option("--out", cal.out_dir, "output directory")->required();
  calibrate->add_option("--draws", cal.draws, "a twin experiment's noise draws (overrides synthesis.draws)")
      ->check(CLI::Range(1, 1000));
  calibrate->add_flag("--quiet", cal.quiet, "no progress output");
  calibrate->add_flag("--resume", cal.resume, "continue a killed run in DIR: its finished points (DIR/points) are not run again");
  rowflow::app::SensitivityArgs sen;
  CLI::App* sensitivity = app.add_subcommand(
      "sensitivity", "local (adjoint), Morris, Sobol and DGSM sensitivities of a scull case's outputs");
  sensitivity->add_option("study", sen.study_path, "sensitivity study file (TOML)")->required()->check(CLI::ExistingFile);
  sensitivity->add_option("--out", sen.out_dir, "output directory")->required();
  sensitivity->add_flag("--resume", sen.resume, "continue DIR/evaluations (same study and code only)");
  sensitivity->add_option("--threads", sen.threads, "evaluations at once per process (0: automatic)")
      ->check(CLI::Range(0, 256));
  sensitivity->add_flag("--quiet", sen.quiet, "no progress output");
  for (int i = 0; i < argc; ++i) opt.command_line += (i ? " " : "") + std::string(argv[i]);
  cal.command_line = opt.command_line;
  sen.command_line = opt.command_line;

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
  // No exception leaves a command: what one throws (a full disk, a file
  // that cannot be written, memory) ends the process with exit code 1 and
  // its cause on stderr, never by std::terminate.
  const std::string command = app.get_subcommands().empty() ? "" : app.get_subcommands()[0]->get_name();
  try {
    if (simulate->parsed()) return rowflow::app::RunSimulate(sim);
    if (parameters->parsed()) return rowflow::app::RunParameters(par);
    if (gradient->parsed()) return rowflow::app::RunGradient(grad);
    if (optimize->parsed()) return rowflow::app::RunOptimize(opt);
    if (synthesize->parsed()) return rowflow::app::RunSynthesize(syn);
    if (calibrate->parsed()) return rowflow::app::RunCalibrate(cal);
    if (sensitivity->parsed()) return rowflow::app::RunSensitivity(sen, &argc, &argv);
  } catch (const std::bad_alloc&) {
    std::fflush(stdout);
    std::fprintf(stderr, "rowflow %s: error: out of memory\n", command.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "rowflow %s: error: %s\n", command.c_str(), e.what());
    return 1;
  } catch (...) {
    std::fflush(stdout);
    std::fprintf(stderr, "rowflow %s: error: an exception of unknown type\n", command.c_str());
    return 1;
  }
  return 2;
}
