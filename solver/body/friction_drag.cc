#include "solver/body/friction_drag.h"

#include <fmt/format.h>

#include <ceres/jet.h>

#include <cmath>

#include "solver/body/friction_drag_law.h"

namespace rowflow {

bool FrictionDragOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    *error = m;
    return false;
  };
  if (!(ittc_a > 0 && ittc_a <= 1)) return fail(fmt::format("drag.ittc_a = {}: allowed (0, 1]", ittc_a));
  if (!(ittc_b >= 0 && ittc_b <= 5)) return fail(fmt::format("drag.ittc_b = {}: allowed [0, 5]", ittc_b));
  if (!(form_factor_k >= -0.5 && form_factor_k <= 2))
    return fail(fmt::format("drag.form_factor_k = {}: allowed [-0.5, 2]", form_factor_k));
  if (!(laminar_coefficient > 0 && laminar_coefficient <= 10))
    return fail(fmt::format("drag.laminar_coefficient = {}: allowed (0, 10]", laminar_coefficient));
  if (!(blend_start_decades >= 0.5 && blend_end_decades >= blend_start_decades + 0.5 &&
        blend_end_decades <= 8))
    return fail(fmt::format(
        "drag.blend_start_decades / blend_end_decades = {} / {}: need 0.5 <= start, start + 0.5 "
        "<= end <= 8 (the ITTC line is singular at 0 decades)",
        blend_start_decades, blend_end_decades));
  if (!(kinematic_viscosity_m2_s > 0 && kinematic_viscosity_m2_s < 1e-3))
    return fail(fmt::format("drag.kinematic_viscosity_m2_s = {}: allowed (0, 1e-3)",
                            kinematic_viscosity_m2_s));
  return true;
}

double FrictionCoefficient(const FrictionDragOptions& o, double re, double* d_cf_d_re) {
  using Jet = ceres::Jet<double, 1>;
  const Jet cf = FrictionCoefficientLaw<Jet>(o, Jet(o.ittc_a), Jet(o.ittc_b), Jet(re, 0));
  if (d_cf_d_re) *d_cf_d_re = re > 1e-12 ? cf.v[0] : 0.0;
  return cf.a;
}

FrictionDrag ComputeFrictionDrag(const FrictionDragOptions& o, double rho, double length_m,
                                 double area_m2, double u) {
  FrictionDrag d;
  d.reynolds = std::abs(u) * length_m / o.kinematic_viscosity_m2_s;
  // Near U = 0, C_f ~ Re^-1/2 so D ~ |U|^1.5 and dD/dU ~ |U|^0.5: both
  // vanish at rest.
  if (u == 0.0 || area_m2 == 0.0) {
    d.friction_coefficient = FrictionCoefficient(o, d.reynolds, nullptr);
    return d;
  }
  using Jet = ceres::Jet<double, 1>;
  const Jet drag = FrictionDragLaw<Jet>(o, Jet(o.ittc_a), Jet(o.ittc_b), Jet(o.form_factor_k), rho,
                                        Jet(length_m), Jet(area_m2), Jet(u, 0));
  d.drag_N = drag.a;
  d.d_drag_d_speed_N_s_m = drag.v[0];
  // C_f from the drag itself: D = 1/2 rho (1 + k) S C_f U |U|.
  d.friction_coefficient = d.drag_N / (0.5 * rho * (1.0 + o.form_factor_k) * area_m2 * u * std::abs(u));
  return d;
}

FrictionDragDerivatives DifferentiateFrictionDrag(const FrictionDragOptions& o, double rho,
                                                  double length_m, double area_m2, double u) {
  FrictionDragDerivatives g;
  if (u == 0.0) return g;
  using Jet = ceres::Jet<double, 6>;
  const Jet drag = FrictionDragLaw<Jet>(o, Jet(o.ittc_a, 3), Jet(o.ittc_b, 4),
                                        Jet(o.form_factor_k, 5), rho, Jet(length_m, 2),
                                        Jet(area_m2, 1), Jet(u, 0));
  g.drag_N = drag.a;
  g.d_speed_N_s_m = drag.v[0];
  g.d_area_N_m2 = drag.v[1];
  g.d_length_N_m = drag.v[2];
  g.d_ittc_a_N = drag.v[3];
  g.d_ittc_b_N = drag.v[4];
  g.d_form_factor_k_N = drag.v[5];
  return g;
}

}  // namespace rowflow
