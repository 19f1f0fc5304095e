// A calibration study file (issue 7), read and checked before any run:
//
//   case = "quad.toml"              # the scull case (flow mode), relative to this file
//   [data]
//   waves = "waves.nc"              # wave frames (wave_frames.h), relative to this file
//   sigma_m = 0.0                   # 0: the file's standard deviation, else estimated
//   [data.names]                    # optional: another layout's names (WaveFrameNames)
//   [[parameters]]                  # one or more
//   name = "drag.friction_scale"    # flow.chezy_m05_s | drag.friction_scale | drag.ittc_b
//   initial = 0.1                   # the start, within [lower, upper]
//   lower = 0.04
//   upper = 0.2
//   [solver]
//   max_iterations = 20
//   identifiability_threshold = 1e-4
//
// Every error is io::ConfigError naming the file, the key, the value and
// the allowed range; unknown keys are refused.
#pragma once

#include <string>
#include <vector>

#include "optimize/calibration/wave_calibration.h"
#include "optimize/calibration/wave_frames.h"

namespace rowflow::calibration {

struct CalibrationStudy {
  std::string path;       // the study file
  std::string case_path;  // resolved
  std::string case_text;  // the case file's text (for best_case.toml)
  std::string waves_path; // resolved
  WaveFrameNames names;
  std::vector<CalibrationParameter> parameters;
  CalibrationOptions options;
};

CalibrationStudy ReadCalibrationStudy(const std::string& path);

}  // namespace rowflow::calibration
