#include "solver/body/oar_drive.h"

#include <cmath>


namespace rowflow {

double OarDrive::BalancedSpeed(double theta, double u, double handle_force_N) const {
  const OarOptions& o = options_;
  if (!(handle_force_N > 0)) return u * std::cos(theta) / o.outboard_m;
  double slope;
  return (u * std::cos(theta) + Slip(theta, u, handle_force_N, &slope)) / o.outboard_m;
}

double OarDrive::Slip(double theta, double u, double handle_force_N, double* slope) const {
  const OarOptions& o = options_;
  const BladeLaw& law = o.blade;
  const double q = 0.5 * law.density_kg_m3 * law.area_m2;
  // G(w) = w (c_D w^2 + 2 c_L v_s^2) / sqrt(w^2 + v_s^2) = target.
  const double target = std::max(handle_force_N, 0.0) * o.inboard_m / o.outboard_m / q;
  const double vs2 = u * u * std::sin(theta) * std::sin(theta);
  const double a = law.drag_coefficient, b = 2 * law.lift_coefficient * vs2;
  auto g = [&](double w, double* dg) {
    const double r2 = w * w + vs2, r = std::sqrt(r2);
    if (r == 0) {
      *dg = 0;
      return 0.0;
    }
    const double num = w * (a * w * w + b);
    *dg = ((3 * a * w * w + b) * r2 - w * num) / (r2 * r);
    return num / r;
  };
  if (target <= 0) {
    *slope = 0;
    return 0.0;
  }
  // G(w) >= c_D w^2 / sqrt(2) once w >= |v_s|: the bracket's top.
  double lo = 0, hi = std::sqrt(2 * target / a) + std::sqrt(vs2) + 1e-3;
  double d;
  while (g(hi, &d) < target && hi < 1e6) hi *= 2;
  // Start from the smaller of the drag-dominated (w >> |v_s|: G ~ c_D w^2)
  // and the lift-dominated (w << |v_s|: G ~ 2 c_L |v_s| w) solutions.
  double w = std::sqrt(target / a);
  if (b > 0) w = std::min(w, target * std::sqrt(vs2) / b);
  w = std::min(w, hi);
  for (int it = 0; it < 100; ++it) {
    const double f = g(w, &d) - target;
    if (f > 0) hi = w; else lo = w;
    double next = d > 0 ? w - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - w) <= 1e-15 * w || hi - lo <= 1e-15 * w) {  // relative: tiny loads near the finish too
      w = next;
      break;
    }
    w = next;
  }
  g(w, slope);
  return w;
}

}  // namespace rowflow
