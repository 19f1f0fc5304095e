// Viscous (skin-friction) drag of the hull: the ITTC-1957 model-ship
// correlation line C_f = a / (log10 Re - b)^2 (a = 0.075, b = 2) on the
// instantaneous wetted surface S, times a form factor (1 + k):
//
//   D = 1/2 rho (1 + k) C_f(Re) S U |U|,   Re = |U| L / nu.
//
// The line is singular at Re = 10^b and a run starts from rest, so C_f
// blends into the laminar flat-plate (Blasius) law 1.328 / sqrt(Re) over
// log10 Re in [b + blend_start_decades, b + blend_end_decades] with a quintic
// smooth step: C_f and D are C2 in U, as the gradients need. Note that
// (1 + k) and a enter the turbulent drag only as the product (1 + k) a; a
// calibration can identify that product, not both.
#pragma once

#include <string>

namespace rowflow {

struct FrictionDragOptions {
  double ittc_a = 0.075;                 // ITTC-1957 numerator
  double ittc_b = 2.0;                   // ITTC-1957 log offset
  double form_factor_k = 0.05;           // (1 + k) on the friction line
  double laminar_coefficient = 1.328;    // Blasius flat plate
  double blend_start_decades = 1.5;      // laminar below 10^(b + start)
  double blend_end_decades = 3.5;        // ITTC above 10^(b + end)
  double kinematic_viscosity_m2_s = 1.0e-6;  // water at 20 C
  bool IsValid(std::string* error) const;
};

struct FrictionDrag {
  double reynolds = 0.0;
  double friction_coefficient = 0.0;  // blended C_f (without 1 + k)
  double drag_N = 0.0;                // opposes U: sign(U) |D|
  double d_drag_d_speed_N_s_m = 0.0;  // dD/dU
};

// All first derivatives of the drag at one point (units in the names: N
// per unit of the variable), exact (forward-mode).
struct FrictionDragDerivatives {
  double drag_N = 0.0;
  double d_speed_N_s_m = 0.0, d_area_N_m2 = 0.0, d_length_N_m = 0.0;
  double d_ittc_a_N = 0.0, d_ittc_b_N = 0.0, d_form_factor_k_N = 0.0;
};

// C_f(Re) of the blended line (dimensionless), with dC_f/dRe.
double FrictionCoefficient(const FrictionDragOptions& o, double reynolds, double* d_cf_d_re);

// Drag for a hull of length `length_m` and wetted surface `wetted_area_m2`
// moving at speed_m_s (signed; the drag has the sign of the speed).
FrictionDrag ComputeFrictionDrag(const FrictionDragOptions& o, double density_kg_m3,
                                 double length_m, double wetted_area_m2, double speed_m_s);

// The drag of ComputeFrictionDrag and its derivatives in the speed, wetted
// area, length and the constants a, b and k (calibration, gradients).
FrictionDragDerivatives DifferentiateFrictionDrag(const FrictionDragOptions& o,
                                                  double density_kg_m3, double length_m,
                                                  double wetted_area_m2, double speed_m_s);

}  // namespace rowflow
