// Hydrostatics of a HullShape in still water, for the fast surge-only mode
// (heave and pitch in hydrostatic balance) and for reports.
//
// The footprint's bounding box is cut into columns (midpoint rule); each
// column keeps its body-frame centre (x_b, y_b), skin depth r_hat, plan area
// and slope factor sqrt(1 + |grad r_hat|^2). At a pose with the deck plane a
// height Z above still water at the reference point and pitch phi (bow-up
// positive) the exact world height of a body point is
// Z + x_b sin(phi) + z_b cos(phi); the small-angle column form used here is
//   depth of water above the skin = max(0, -(Z + x_b phi) - r_hat),
// i.e. sin(phi) ~ phi, cos(phi) ~ 1 and columns stay vertical in the body
// frame (the skin's fore-aft shift -r_hat phi is dropped). The errors are
// O(phi^2) in volume and O(phi T / L) in lever arms: negligible for rowing
// shells, whose trim stays well below a degree.
//
// A column along the waterline is partly wet. Its water depth d enters
// through the smoothed ramp R(d) = eps rho(d/eps)
// for |d| < eps (R = d above, 0 below), rho' the quintic smooth step from 0
// at -eps to 1 at +eps: R is C3 in d, its slope f = R'(d) is the column's
// wet fraction, so volume, waterplane, stiffness and wetted area are smooth
// functions of the pose (the forward model's gradients need that). eps is a
// quarter of sqrt(7 (a^2 + b^2) / 12), a and b the skin's rise across the
// column along x and y from its corners. Columns outside the
// footprint (r_hat = 0) are not kept, so water over an awash deck counts
// only within the footprint, as in HullShape::DisplacedVolume_m3.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "solver/hull/hull_pose.h"
#include "solver/hull/hull_shape.h"

namespace rowflow {

// Column sums at one pose. The derivatives are exact for the smoothed sums.
struct HydrostaticState {
  double displaced_volume_m3 = 0.0;  // V = sum w depth
  double heave_force_N = 0.0;        // rho g V, upward
  // About the reference point, bow-up positive: rho g sum w depth x_b
  // (buoyancy ahead of the reference point lifts the bow).
  double pitch_moment_Nm = 0.0;
  double waterplane_area_m2 = 0.0;         // A_wp = sum of w f (wet fractions)
  double dforce_dz_N_per_m = 0.0;          // -rho g A_wp
  double dforce_dpitch_N_per_rad = 0.0;    // -rho g sum_wet w x_b
  double dmoment_dz_N = 0.0;               // -rho g sum_wet w x_b (N m per m)
  double dmoment_dpitch_Nm_per_rad = 0.0;  // -rho g sum_wet w x_b^2
  // Skin area below the water: sum of w f sqrt(1 + |grad r|^2).
  double wetted_area_m2 = 0.0;
  // Waterline length: sum over the strips along x of dx times the wet
  // fraction of the strip's deepest column, metres.
  double waterline_length_m = 0.0;
  // Centre of buoyancy along x_b, metres; NaN when nothing is submerged.
  double center_of_buoyancy_x_m = std::numeric_limits<double>::quiet_NaN();
};

struct HydrostaticEquilibrium {
  enum class Termination { kNotRun, kConverged, kCannotFloat, kNoConvergence };
  Termination termination = Termination::kNotRun;
  std::string message = "not run";
  double deck_height_m = std::numeric_limits<double>::quiet_NaN();  // Z
  double pitch_rad = std::numeric_limits<double>::quiet_NaN();      // phi, bow-up
  int newton_iterations = 0;
  HydrostaticState state;  // at (deck_height_m, pitch_rad)
};

class HullHydrostatics {
 public:
  struct Options {
    // Midpoint columns across the footprint's bounding box. The volume error
    // falls like h^2 or faster (2.9 observed on the semi-ellipsoid; the
    // integrand is kinked along the waterline), the wetted area's like h:
    // 800 x 64 puts the 6 m x 0.8 m semi-ellipsoid's volume within 1e-5 and
    // its wetted area within 0.3 %, the fitted single's volume within 4e-5,
    // with about 40k columns inside the footprint (~50 us per evaluation).
    int columns_along_x = 800;
    int columns_along_y = 64;
    bool IsValid(std::string* error) const;
  };

  struct Column {
    double x_b_m, y_b_m;
    double r_hat_m;       // skin below the deck plane (< 0)
    double plan_area_m2;  // quadrature weight w
    double slope_factor;  // sqrt(1 + |grad r_hat|^2): skin area per plan area
    double smoothing_m;   // eps of the smoothed ramp (see above), metres
    bool keel;            // the deepest column of its strip along x
    double strip_dx_m;    // width of its strip along x
  };

  // Reads `shape` only here; throws std::invalid_argument on invalid options.
  HullHydrostatics(const HullShape& shape, const Options& options);
  explicit HullHydrostatics(const HullShape& shape) : HullHydrostatics(shape, Options()) {}

  // Uses pose.z_m (Z) and pose.pitch_rad (phi); x_m and y_m do not matter.
  HydrostaticState Evaluate(const HullPose& pose, double density_kg_m3, double gravity_m_s2) const;

  // Upright free floating: rho g V = m g and the centre of buoyancy under the
  // centre of mass (the moment of the weight, -m g x_G, balances the
  // buoyancy's; the height of the centre of mass drops out in the
  // small-angle column form). Newton on the 2 x 2 system from the deck plane
  // level at the water, with backtracking on the scaled residual. Fails with
  // kCannotFloat, naming the numbers, when the mass exceeds what the level
  // hull displaces with its deck at the water, when x_G lies outside the
  // footprint, or when balance would put the deck under water at one end.
  // Throws std::invalid_argument for non-positive mass, density or gravity.
  HydrostaticEquilibrium FindEquilibrium(double mass_kg, double center_of_mass_x_b_m,
                                         double density_kg_m3, double gravity_m_s2) const;

  const std::vector<Column>& columns() const { return columns_; }

 private:
  std::string shape_name_;
  std::vector<Column> columns_;               // inside the footprint only
  double min_x_b_m_ = 0.0, max_x_b_m_ = 0.0;  // footprint box along x_b
};

}  // namespace rowflow
