#include "solver/body/oar_blade.h"

#include <cmath>

namespace rowflow {

BladeForce ComputeBladeForce(const BladeLaw& law, double theta, const Eigen::Vector2d& v,
                             double immersion) {
  BladeForce out;
  const double speed2 = v.squaredNorm();
  if (speed2 == 0.0 || immersion <= 0.0) return out;
  const double speed = std::sqrt(speed2);
  const Eigen::Vector2d e_s(-std::sin(theta), std::cos(theta)), n(std::cos(theta), std::sin(theta));
  const double v_s = v.dot(e_s), v_n = v.dot(n);
  // With the signed angle alpha' of v from the chord, sin^2 = v_n^2 / |v|^2
  // and sin(2 alpha') = 2 v_s v_n / |v|^2; the lift along -rot90(v)/|v|
  // points away from the face's motion for every sign of v_s and v_n, and
  // the force is smooth in v away from v = 0.
  const Eigen::Vector2d rot90 = (-v_n * e_s + v_s * n) / speed;
  const double q = 0.5 * law.density_kg_m3 * law.area_m2 * immersion * speed2;
  out.force_N = q * (-law.drag_coefficient * (v_n * v_n / speed2) * (v / speed) -
                     law.lift_coefficient * (2 * v_s * v_n / speed2) * rot90);
  out.normal_force_N = out.force_N.dot(n);
  out.angle_of_attack_rad = std::atan2(std::abs(v_n), std::abs(v_s));
  return out;
}

}  // namespace rowflow
