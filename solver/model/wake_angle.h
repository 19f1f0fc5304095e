// Automatic measurement of the wake half-angle (paper section 4.2) from an
// elevation field: on lines parallel to the track at lateral distances
// |y - y_track| in [y_min, y_max] (both sides), scan from the bow downstream
// and take the leading crest: the first local maximum of eta after eta first
// exceeds `threshold` times the line's largest elevation, located to
// sub-sample accuracy by a parabola through the three samples around it.
// Alternatively (method kLobeCentroid) the point of the line is the centroid
// int x eta dx / int eta dx of the leading positive lobe (the contiguous
// interval around that crest where eta exceeds 5 % of the crest): a first moment, which symmetric
// numerical diffusion and dispersion of the front leave in place, where the
// crest itself drifts.
// A straight line x = a + b |y| fitted to the crest points gives the front;
// the half-angle is beta = atan(-1 / b). Theory (shallow water, U > c):
// beta = asin(sqrt(g h) / U).
#pragma once

#include <string>
#include <vector>

#include "solver/mesh/cell_field_sampler.h"

namespace rowflow {

struct WakeAngleOptions {
  enum class Method { kCrest, kLobeCentroid };
  Method method = Method::kLobeCentroid;
  double y_min_m = 2.0, y_max_m = 6.0;  // lateral band, from the track
  int lines = 9;                        // per side
  double sample_spacing_m = 0.05;
  double threshold = 0.3;
};

struct WakeAngleResult {
  bool ok = false;
  double half_angle_deg = 0.0;
  double fit_rms_m = 0.0;        // rms distance of crest points from the fitted front
  int crest_points = 0;
  std::vector<std::array<double, 2>> crests_m;  // (|y - y_track|, x)
  std::string message;
};

// Track along +x through (x_bow_m, y_track_m); the scan runs from x_bow_m
// toward -x to the edge of omega.
WakeAngleResult MeasureWakeAngle(const Mesh& mesh, const CellFieldSampler& sampler,
                                 const Eigen::VectorXd& eta_cell_m, double x_bow_m,
                                 double y_track_m, const WakeAngleOptions& options);

}  // namespace rowflow
