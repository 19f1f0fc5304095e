#include "solver/body/oar_drive.h"

#include <cmath>

#include "solver/body/oar_blade.h"

namespace rowflow {

OarLoads& OarLoads::operator+=(const OarLoads& o) {
  handle_force_N += o.handle_force_N;
  handle_power_W += o.handle_power_W;
  blade_loss_W += o.blade_loss_W;
  propulsive_force_N += o.propulsive_force_N;
  hands_force_x_N += o.hands_force_x_N;
  blade_slip_m_s += o.blade_slip_m_s;
  drive_fraction += o.drive_fraction;
  return *this;
}

OarLoads OarLoads::Scaled(double s) const {
  OarLoads r = *this;
  r.handle_force_N *= s;
  r.handle_power_W *= s;
  r.blade_loss_W *= s;
  r.propulsive_force_N *= s;
  r.hands_force_x_N *= s;
  r.blade_slip_m_s *= s;
  r.drive_fraction *= s;
  return r;
}

double OarDrive::BalancedSpeed(double theta, double u, double handle_force_N) const {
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
  if (target <= 0) return u * std::cos(theta) / o.outboard_m;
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
    if (std::abs(next - w) <= 1e-15 * std::max(1.0, w) || hi - lo <= 1e-15 * std::max(1.0, w)) {
      w = next;
      break;
    }
    w = next;
  }
  return (u * std::cos(theta) + w) / o.outboard_m;
}

OarLoads OarDrive::Loads(double theta, double omega, double u, double immersion) const {
  const OarOptions& o = options_;
  const double c = std::cos(theta), s = std::sin(theta);
  const Eigen::Vector2d v(u - o.outboard_m * c * omega, -o.outboard_m * s * omega);
  const Eigen::Vector2d f = BladeForceLaw<double>(o.blade.area_m2, o.blade.lift_coefficient,
                                                  o.blade.drag_coefficient, o.blade.density_kg_m3,
                                                  theta, v, immersion);
  const double n = o.oars_per_rower();
  OarLoads l;
  l.handle_force_N = f.dot(Eigen::Vector2d(c, s)) * o.outboard_m / o.inboard_m;
  l.handle_power_W = n * l.handle_force_N * o.inboard_m * omega;
  l.blade_loss_W = -n * f.dot(v);
  l.propulsive_force_N = n * f.x();
  l.hands_force_x_N = -n * l.handle_force_N * c;
  l.blade_slip_m_s = immersion > 0 ? v.norm() : 0.0;
  l.drive_fraction = 1.0;
  return l;
}

}  // namespace rowflow
