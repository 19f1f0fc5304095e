// `rowflow calibrate STUDY.toml --out DIR`: fits a scull case's Chezy
// coefficient and drag constants to wave frames (the study file:
// optimize/calibration/calibration_study.h; the method:
// optimize/calibration/wave_calibration.h), with progress per iteration
// (cost, gradient norm, step). Writes:
//   DIR/calibrated.json  per parameter its estimate, std (null: not
//                        identified), identified, initial, bounds and, for
//                        data from rowflow synthesize, true; the
//                        correlation and covariance, the weighted
//                        Jacobian's singular values and directions, initial
//                        and final cost, iterations, termination, sigma,
//                        observations, forward runs and tangent sweeps
//   DIR/best_case.toml   the case with the estimates written in (re-runs
//                        with rowflow simulate)
// Exit codes: 0 written; 1 the calibration failed (calibrated.json says
// why); 2 bad input (nothing written).
#pragma once

#include <string>

namespace rowflow::app {

struct CalibrateArgs {
  std::string study_path, out_dir;
  bool quiet = false;
};

int RunCalibrate(const CalibrateArgs& args);

}  // namespace rowflow::app
