// A parametric racing-shell hull fitted to published main dimensions.
//
// Family (body axes of hull_shape.h, origin on the deck plane at midships):
// elliptic sections r_hat = -D(x) sqrt(1 - (y / b(x))^2) with
//   keel depth        D(x) = D0 g(x),
//   deck half-breadth b(x) = b0 sqrt(g(x)),   g(x) = 1 - |2 x / L_d|^p,
// so the skin is r_hat = -D0 sqrt(g (g - (y / b0)^2)), symmetric fore and aft,
// with a rounded (square-root) plan form at the deck ends. The fullness
// exponent p >= 1 keeps the gradient finite everywhere but at the deck edge
// |y| = b(x), where the skin turns vertical (the gradient is capped there as
// in SemiEllipsoidHull).
//
// Floating upright with the deck plane a freeboard f above still water, the
// waterline is where D(x) = f: waterline length L_wl = L_d (1 - f/D0)^(1/p),
// waterline beam B_wl = 2 b0 sqrt(1 - (f/D0)^2) (at midships), draft
// T = D0 - f, and the volume follows from the segment areas of the sections.
// Fit() inverts these: D0, b0 in closed form, p by a 1-D root find on the
// displaced volume (which grows monotonically with p), then L_d.
#pragma once

#include <string>

#include "solver/hull/hull_shape.h"

namespace rowflow {

// Main dimensions at the design waterline, as published for a hull.
struct RacingShellDimensions {
  double displaced_volume_m3 = 0.0;  // V; required (> 0)
  double waterline_length_m = 0.0;   // L_wl; required (> 0)
  double waterline_beam_m = 0.0;     // B_wl, the largest breadth at the waterline; required (> 0)
  double draft_m = 0.0;              // T, keel below the waterline at its deepest; required (> 0)
  // Freeboard f of the deck plane above the design waterline, in drafts
  // (> 0). The default f = T puts the keel at D0 = 2T below the deck plane,
  // with the waterline half-way down the midship section; smaller values give
  // fuller (closer to semicircular) sections and less flare above water.
  double freeboard_per_draft = 1.0;
};

// Parameters of the family, the result of a fit.
struct RacingShellParameters {
  double deck_length_m = 0.0;        // L_d, length of the footprint
  double deck_half_breadth_m = 0.0;  // b0, at midships
  double keel_depth_m = 0.0;         // D0, below the deck plane at midships
  double fullness_exponent = 0.0;    // p (>= 1): larger is fuller toward the ends
};

class RacingShellHull final : public HullShapeFromDepth<RacingShellHull> {
 public:
  // Throws std::invalid_argument, naming the dimension, its value and the
  // feasible range, when the dimensions are not positive or no exponent p in
  // [kMinFullnessExponent, kMaxFullnessExponent] reproduces the volume.
  static RacingShellHull Fit(const RacingShellDimensions& dimensions);
  static constexpr double kMinFullnessExponent = 1.0;
  static constexpr double kMaxFullnessExponent = 50.0;

  // Presets (fresh-water displacement). Sources are in the .cc file.
  static RacingShellHull EmpacherSingle();  // V 0.104 m^3, L 7.93 m, B 0.274 m, T 0.101 m
  static RacingShellHull Eight();           // V 0.862 m^3, L 17.22 m, B 0.554 m, T 0.193 m
  static RacingShellHull Quad();            // V 0.423 m^3, L, B, T interpolated (see .cc)
  static RacingShellHull Double();          // V 0.218 m^3, interpolated alike
  // L, B, T on the power law in V through the single and the eight.
  static RacingShellHull Interpolated(double displaced_volume_m3);

  Eigen::Vector2d footprint_min_m() const override;
  Eigen::Vector2d footprint_max_m() const override;
  double max_depth_m() const override { return parameters_.keel_depth_m; }
  // Closed form across each section (elliptic segment area), composite
  // Simpson along x after a change of variable that makes the integrand
  // smooth at the waterline ends; about 1e-12 relative.
  double DisplacedVolume_m3(double freeboard_m) const override;
  std::string name() const override { return "racing_shell"; }

  const RacingShellDimensions& dimensions() const { return dimensions_; }
  const RacingShellParameters& parameters() const { return parameters_; }
  // Deck-plane height above still water at the design waterline, metres.
  double design_freeboard_m() const {
    return dimensions_.freeboard_per_draft * dimensions_.draft_m;
  }

 private:
  friend class HullShapeFromDepth<RacingShellHull>;
  // r_hat and (when gx, gy are not null) its gradient (HullShapeFromDepth).
  template <typename T>
  T DepthT(const T& x, const T& y, T* gx, T* gy) const;
  RacingShellHull(const RacingShellDimensions& dimensions, const RacingShellParameters& parameters)
      : dimensions_(dimensions), parameters_(parameters) {}

  RacingShellDimensions dimensions_;
  RacingShellParameters parameters_;
};

}  // namespace rowflow
