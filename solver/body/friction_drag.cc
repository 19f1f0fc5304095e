#include "solver/body/friction_drag.h"

#include <fmt/format.h>

#include <cmath>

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
  const double tiny = 1e-12;
  re = std::max(re, tiny);
  const double lam = o.laminar_coefficient / std::sqrt(re);
  const double d_lam = -0.5 * lam / re;
  const double x = std::log10(re) - o.ittc_b;  // decades above the singularity
  const double s = (x - o.blend_start_decades) / (o.blend_end_decades - o.blend_start_decades);
  if (s <= 0) {
    if (d_cf_d_re) *d_cf_d_re = d_lam;
    return lam;
  }
  const double turb = o.ittc_a / (x * x);
  const double dx_dre = 1.0 / (re * std::log(10.0));
  const double d_turb = -2.0 * o.ittc_a / (x * x * x) * dx_dre;
  if (s >= 1) {
    if (d_cf_d_re) *d_cf_d_re = d_turb;
    return turb;
  }
  const double w = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
  const double dw_ds = 30.0 * s * s * (1.0 - s) * (1.0 - s);
  const double dw_dre = dw_ds * dx_dre / (o.blend_end_decades - o.blend_start_decades);
  if (d_cf_d_re) *d_cf_d_re = w * d_turb + (1 - w) * d_lam + dw_dre * (turb - lam);
  return w * turb + (1 - w) * lam;
}

FrictionDrag ComputeFrictionDrag(const FrictionDragOptions& o, double rho, double length_m,
                                 double area_m2, double u) {
  FrictionDrag d;
  const double speed = std::abs(u);
  d.reynolds = speed * length_m / o.kinematic_viscosity_m2_s;
  double dcf_dre = 0;
  d.friction_coefficient = FrictionCoefficient(o, d.reynolds, &dcf_dre);
  const double c = 0.5 * rho * (1.0 + o.form_factor_k) * area_m2;
  // D = c C_f(Re) U|U|; near U = 0, C_f ~ Re^-1/2 so D ~ |U|^1.5 and dD/dU ~
  // |U|^0.5: both vanish at rest.
  if (speed == 0.0) return d;
  d.drag_N = c * d.friction_coefficient * u * speed;
  const double dre_du = length_m / o.kinematic_viscosity_m2_s;  // for |U|
  d.d_drag_d_speed_N_s_m = c * (2.0 * speed * d.friction_coefficient +
                                speed * speed * dcf_dre * dre_du);
  return d;
}

}  // namespace rowflow
