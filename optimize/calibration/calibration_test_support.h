// Shared by the calibration's tests: the video of the CI quad's twin data.
#pragma once

#include "optimize/calibration/synthetic_video.h"

namespace rowflow::testing {

// Earth-fixed video over x in [-6, 6] m, y in [-2, 2] m with 0.25 m pixels
// at 15 Hz, noise-free: the view the CI quad's (tests/test_support.h,
// CiQuadDerivativeCase) calibration tests film.
inline calibration::VideoOptions CiQuadView() {
  calibration::VideoOptions o;
  o.x_min_m = -6.0;
  o.x_max_m = 6.0;
  o.y_min_m = -2.0;
  o.y_max_m = 2.0;
  o.pixel_m = 0.25;
  o.frame_rate_hz = 15.0;
  return o;
}

}  // namespace rowflow::testing
