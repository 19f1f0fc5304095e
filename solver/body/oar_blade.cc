#include "solver/body/oar_blade.h"

#include <cmath>

namespace rowflow {

BladeForce ComputeBladeForce(const BladeLaw& law, double theta, const Eigen::Vector2d& v,
                             double immersion) {
  BladeForce out;
  out.force_N = BladeForceLaw<double>(law.area_m2, law.lift_coefficient, law.drag_coefficient,
                                      law.density_kg_m3, theta, v, immersion);
  out.normal_force_N = out.force_N.dot(Eigen::Vector2d(std::cos(theta), std::sin(theta)));
  const double v_s = -v.x() * std::sin(theta) + v.y() * std::cos(theta),
               v_n = v.x() * std::cos(theta) + v.y() * std::sin(theta);
  if (v.squaredNorm() > 0 && immersion > 0) out.angle_of_attack_rad = std::atan2(std::abs(v_n), std::abs(v_s));
  return out;
}

}  // namespace rowflow
