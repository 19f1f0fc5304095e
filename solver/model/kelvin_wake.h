// Automatic measurement of a Kelvin ship-wave pattern (deep-water, subcritical
// wake) from a steady elevation field eta (m). The boat moves along +x on the
// track y = y_track; d = x_ref - x (m) is the distance behind a reference
// point x_ref (for example the bow).
//
// Wake half-angle (deg). The cusp lines of the pattern are where the wave
// amplitude is largest at each distance behind the boat. At `sections`
// evenly spaced distances d in [d_min, d_max], the amplitude envelope
//   A(y) = max |eta(x, y)| over x in [x_ref - d - w / 2, x_ref - d + w / 2]
// (w = envelope_window_m, the window that removes the wave phase) is sampled
// every sample_spacing_m in x and in y, for |y - y_track| in
// [y_inner, half_width] on each side. The outermost local maximum of A that
// exceeds `threshold` times the side's largest envelope, located to
// sub-sample accuracy by a parabola through the three samples around it, is
// the cusp point (d, |y - y_track|) of that side. A side yields no point
// when its envelope is flat, has no interior maximum above the threshold, or
// is still rising above the threshold at half_width (the cusp crest lies just
// outside the band). A cusp line further outside the band is not seen at
// all, and an inner maximum above the threshold is taken for it: the band
// must hold the cusp lines out to d_max (plus tan(half-angle) * w / 2, the
// ridge's lateral travel across the window). The straight line
// |y - y_track| = a + b d is fitted by least squares to the cusp points of
// both sides (the intercept a is free, so neither the apex of the wedge nor a
// constant offset of the envelope maxima matters); the half-angle is
// atan(b). Kelvin's deep-water theory: asin(1/3) = 19.47 deg.
// Accuracy: where the window's largest |eta| falls depends on the phase of
// the cusp waves, so a cusp point lies up to tan(half-angle) * w / 2 from the
// cusp line (0.18 m for w = 1 m at 19.47 deg). Sections much closer than
// the half wavelength of those waves along x average this out (81 sections
// over 8 m, 0.1 m apart: within 0.2 deg at every phase in the synthetic
// test); sections about that far apart (the default 9 over 8 m, with 2 m
// transverse waves whose cusp waves repeat every 0.8 m in |eta|) sample it
// at aliased phases and can leave the angle off by up to about 1 deg: a
// case that measures sets `sections` (experiments/kelvin_wake.toml: 81).
//
// cusp = "outer_flank" takes instead, per section and side, the point of
// steepest outward descent A(y - b/2) - A(y + b/2) (b = flank_baseline_m,
// longer than the mesh spacing so that the interpolant's piecewise-constant
// slope averages out) outward of the outermost maximum above the threshold
// (of the largest sample when the envelope only falls), located by the same
// parabola: the inflection of the envelope's outer flank. Near a caustic the wave
// amplitude is Airy's, A ~ Ai(xi) with xi the scaled distance outward from
// the cusp line, and Ai'' = xi Ai vanishes at xi = 0: the caustic is where
// the amplitude descends steepest, while Ai's maximum lies inside it at
// xi = -1.02, a lateral distance that grows as d^(1/3) (so the outermost
// maximum underestimates the angle), and where damping or a finite hull's
// near field leave the envelope a single broad hump, with no maximum at the
// cusp line at all, the flank is still there. The side needs the envelope
// below the threshold at half_width_m.
//
// Transverse wavelength (m). eta is sampled on the track from d = d_min to
// d = d_max every sample_spacing_m; the zero crossings of eta minus its mean
// over that segment (linear interpolation between samples) give
//   lambda = 2 (last crossing - first crossing) / (crossings - 1).
// Theory (deep water): lambda = 2 pi U^2 / g.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "solver/mesh/cell_field_sampler.h"

namespace rowflow {

struct KelvinWakeOptions {
  // Distances behind x_ref of the first and last section, metres; the
  // transverse wavelength is measured over the same interval of the track.
  double d_min_m = 2.0, d_max_m = 10.0;
  // Number of sections (distances) for the cusp lines, evenly spaced; see
  // the accuracy note above.
  int sections = 9;
  // Lateral band of the envelope, |y - y_track| in [y_inner_m, half_width_m]
  // on each side, metres. y_inner_m keeps the transverse-wave crest on the
  // track out of the search.
  double half_width_m = 6.0;
  double y_inner_m = 0.3;
  // Sample spacing along x and y, metres.
  double sample_spacing_m = 0.02;
  // Length along x over which |eta| is maximised at each section, metres; at
  // least half the wavelength of the waves at the cusp removes their phase.
  double envelope_window_m = 1.0;
  // Fraction of the side's largest envelope (or steepest descent, for
  // "outer_flank") that a cusp point must exceed.
  double threshold = 0.2;
  // How a section's cusp point is found: "outermost_maximum" of the
  // envelope or the "outer_flank"'s inflection (see above).
  std::string cusp = "outermost_maximum";
  // "outer_flank": the baseline of the envelope's descent, metres.
  double flank_baseline_m = 0.1;

  // False, with the key, its value and the allowed range in *error, when an
  // option is out of range (keys prefixed "output.kelvin_wake.").
  bool IsValid(std::string* error) const;
};

struct KelvinWakeResult {
  // True when both the half-angle and the wavelength were measured; when
  // false, `message` names every failure and the quantities that could be
  // measured are still filled in.
  bool ok = false;
  double half_angle_deg = 0.0;           // atan of the fitted cusp-line slope
  double transverse_wavelength_m = 0.0;  // on the track, over [d_min_m, d_max_m]
  // rms of the lateral residuals |y - y_track| - (a + b d) of the cusp points.
  double fit_rms_m = 0.0;
  int cusp_points = 0;
  // (d, |y - y_track|) of each cusp point, both sides.
  std::vector<std::array<double, 2>> cusp_points_m;
  // Zero crossings of eta - mean on the track.
  int crossings = 0;
  std::string message;
};

// eta_cell_m: elevation per cell of `mesh` (m); `sampler` is built on the
// same mesh. Never throws for a bad field or options: ok = false instead.
KelvinWakeResult MeasureKelvinWake(const Mesh& mesh, const CellFieldSampler& sampler,
                                   const Eigen::VectorXd& eta_cell_m, double x_ref_m,
                                   double y_track_m, const KelvinWakeOptions& options);

}  // namespace rowflow
