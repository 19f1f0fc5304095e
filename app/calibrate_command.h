// `rowflow calibrate STUDY.toml --out DIR [--draws N] [--resume] [--quiet]`: fits a
// scull case's Chezy coefficient, drag constants and the data's offsets to
// wave frames and the boat's track (the study file:
// optimize/calibration/calibration_study.h; the method:
// optimize/calibration/wave_calibration.h; what is written:
// optimize/calibration/calibration_runner.h), with progress per iteration
// (cost, gradient norm, step). --draws N repeats a twin experiment's
// calibration on N noise draws.
// Exit codes: 0 written; 1 the calibration or the report failed
// (calibrated.json says why when it got that far); 2 bad input (nothing
// written).
#pragma once

#include <string>

namespace rowflow::app {

struct CalibrateArgs {
  std::string study_path, out_dir, command_line;
  int draws = 0;  // 0: the study's
  bool quiet = false;
  bool resume = false;  // --resume: replay DIR/points
};

int RunCalibrate(const CalibrateArgs& args);

}  // namespace rowflow::app
